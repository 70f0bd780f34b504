/*  plunit: the per-step shortcuts of prolog/ keep every answer as it was.

    - scene_state:rel/4 (kept a plain member/2: a sorted-run scan cost more
      inferences than it saved) answers every edge, in order, also after the
      projection's put_rel/5 and remove_rels_of/3 (now a plain recursion);
    - world:event_scene/4 derives an event's scene once per request (a memo
      that api_call/3 starts and ends): outside a request nothing is memoised,
      and a memoised scene equals a freshly derived one.
*/
:- use_module(support).
:- use_module(recover_prolog(world)).
:- use_module(recover_prolog(scene_state)).
:- use_module(recover_prolog(recover), [api_call/3]).

:- begin_tests(speed).

speed_obs(Obs) :-
    obs([o(a, 'Mug', [clean]), o(b, 'CounterTop', []), o(c, 'Cabinet', [closed]),
         o(d, 'Plate', []), o(e, 'Floor', [])],
        [[a, on_top_of, b], [a, near, d], [a, near, c], [b, on_top_of, e], [c, near, b],
         [d, inside, c], [d, near, a], [d, blocking, a], [zz, near, a]], Obs).

test(rel_with_a_known_subject_answers_as_member_does) :-
    speed_obs(Obs),
    scene_from_observation(Obs, none, Scene),
    Scene = scene(_, Rels, _, _, _),
    forall(member(S, [a, b, c, d, e, zz, '0', zzz, nothing]),
           ( findall(P-O, rel(Scene, S, P, O), Got),
             findall(P-O, member(r(S, P, O), Rels), Want),
             assertion(Got == Want) )),
    findall(O, rel(Scene, a, near, O), Near), assertion(Near == [c, d]),
    assertion(\+ rel(Scene, e, _, _)),
    findall(S-P-O, rel(Scene, S, P, O), All),         % an unknown subject: every edge
    findall(S-P-O, member(r(S, P, O), Rels), AllWant),
    assertion(All == AllWant).

test(rel_of_the_held_object_still_names_the_gripper) :-
    obs([o(a, 'Mug', [])], [[a, inside, robot_gripper]], Obs),
    scene_from_observation(Obs, none, Scene),
    findall(P-O, rel(Scene, a, P, O), Got),
    assertion(Got == [inside-robot_gripper]).

test(rel_after_put_rel_and_remove_rels_of) :-
    speed_obs(Obs),
    scene_from_observation(Obs, none, S0),
    put_rel(S0, a, inside, c, S1), remove_rels_of(S1, d, S2),
    S2 = scene(_, Rels, _, _, _),
    forall(member(S, [a, b, c, d]),
           ( findall(P-O, rel(S2, S, P, O), Got),
             findall(P-O, member(r(S, P, O), Rels), Want),
             assertion(Got == Want) )).

test(no_memo_outside_a_request) :-
    fresh_session(S),
    speed_obs(Obs),
    record_observation(S, Obs, E),
    event_scene(S, E, none, Sc1),
    forget_session(S), new_session(S, [], []),        % the same ids, other facts
    obs([o(a, 'Cup', [])], [], Obs2),
    record_observation(S, Obs2, E2),
    assertion(E2 == E),
    event_scene(S, E2, none, Sc2),
    Sc2 = scene(Objs2, _, _, _, _),
    assertion(Objs2 == [a-'Cup']),
    assertion(Sc1 \== Sc2),
    forget_session(S).

test(memo_gives_the_derived_scene_and_ends_with_the_request) :-
    fresh_session(S),
    speed_obs(Obs),
    record_observation(S, Obs, E),
    world:derive_scene(S, E, x, Want),
    scene_memo_start,
    event_scene(S, E, none, First),
    event_scene(S, E, x, Again),                      % from the memo, another At
    scene_memo_stop,
    assertion(Again == Want),
    First = scene(O, R, St, H, At1),
    assertion(At1 == none),
    assertion(Want = scene(O, R, St, H, x)),
    assertion(nb_getval(recover_scene_memo, off)),
    forget_session(S).

test(a_request_leaves_no_memo_behind) :-
    atom_json_dict(Req, _{op:"ping"}, [as(string)]),
    api_call(Req, 10, _),
    assertion(( nb_current(recover_scene_memo, M) -> M == off ; true )),
    atom_json_dict(Bad, _{op:"no_such_op"}, [as(string)]),
    api_call(Bad, 10, Out),
    assertion(sub_string(Out, _, _, _, "unknown operation")),
    assertion(( nb_current(recover_scene_memo, M2) -> M2 == off ; true )).

:- end_tests(speed).
