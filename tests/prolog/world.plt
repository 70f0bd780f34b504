/*  plunit: prolog/world.pl, the per-session event store (the only dynamic state).
*/
:- use_module(support).
:- use_module(recover_prolog(world)).
:- use_module(recover_prolog(scene_state)).

:- begin_tests(world).

% Every dynamic predicate of the world module that is keyed by session id
% holds nothing for S (robust to new dynamic predicates being added).
nothing_stored_for(S) :-
    forall(( world_dynamic(N, A),
             functor(G, N, A), arg(1, G, S) ),
           \+ world:G).

world_dynamic(N, A) :-
    predicate_property(world:H, dynamic),
    \+ predicate_property(world:H, imported_from(_)),
    functor(H, N, A), A >= 1.

facts_of(S, Count) :-
    aggregate_all(count,
                  ( world_dynamic(N, A), functor(G, N, A), arg(1, G, S), world:G ),
                  Count).

mug_obs(Where, Obs) :-
    id(mug, M), id(counter, C), id(floor, F),
    obs([o(M, 'Mug', [clean, empty]), o(C, 'CounterTop', []), o(F, 'Floor', [])],
        [[M, Where, C]], Obs).
held_obs(Obs) :-
    id(mug, M), id(counter, C), id(floor, F),
    obs([o(M, 'Mug', [clean, empty]), o(C, 'CounterTop', []), o(F, 'Floor', [])],
        [[M, inside, robot_gripper]], Obs).

test(new_session_creates_an_empty_session) :-
    fresh_session(S, [h(h1, 'Vegan')], [st(x1, clean)]),
    session_exists(S),
    session_humans(S, [h(h1, 'Vegan')]),
    session_goals(S, [st(x1, clean)]),
    event_count(S, 0),
    \+ latest_observation(S, _),
    session_robot_at(S, none).

test(unknown_session_does_not_exist) :-
    \+ session_exists('plunit-never-created'),
    event_count('plunit-never-created', 0).

test(new_session_on_an_existing_id_starts_over) :-
    fresh_session(S), mug_obs(on_top_of, O),
    record_observation(S, O, _), event_count(S, 1),
    new_session(S, [], []),
    event_count(S, 0),
    \+ latest_observation(S, _),
    \+ has_object(S, _, _, _).

test(record_observation_stores_objects_states_and_triples_verbatim) :-
    fresh_session(S), mug_obs(on_top_of, O),
    record_observation(S, O, E),
    id(mug, M), id(counter, C),
    once(has_object(S, E, M, 'Mug')),
    once(has_obj_state(S, E, M, clean)), once(has_obj_state(S, E, M, empty)),
    once(has_triple(S, E, M, on_top_of, C)),
    latest_observation(S, E),
    event(S, E, observation, 1).

test(record_observation_infers_the_empty_gripper) :-
    fresh_session(S), mug_obs(on_top_of, O),
    record_observation(S, O, E),
    has_triple(S, E, nothing, inside, robot_gripper).

test(record_observation_does_not_add_an_empty_gripper_when_something_is_held) :-
    fresh_session(S), held_obs(O),
    record_observation(S, O, E),
    id(mug, M),
    has_triple(S, E, M, inside, robot_gripper),
    \+ has_triple(S, E, nothing, inside, robot_gripper).

test(record_action_links_pre_and_post_observations) :-
    fresh_session(S), mug_obs(on_top_of, O1), held_obs(O2), id(mug, M),
    record_observation(S, O1, Pre),
    record_action(S, pick_up(M), true, none, O2, E),
    event_action(S, E, pick_up(M)),
    has_preconditions(S, E, Pre),
    has_postconditions(S, E, Post),
    Post \== Pre,
    latest_observation(S, Post),
    has_triple(S, Post, M, inside, robot_gripper),
    event_reported(S, E, true),
    \+ event_sound(S, E, _).

test(record_action_stores_the_sound_and_the_report) :-
    fresh_session(S), mug_obs(on_top_of, O1), id(floor, F), id(mug, M),
    record_observation(S, O1, _),
    record_action(S, navigate_to_obj(F), false, 'ObjectDropSound', O1, E),
    event_sound(S, E, 'ObjectDropSound'),
    event_reported(S, E, false),
    record_action(S, pick_up(M), unknown, none, O1, E2),
    \+ event_reported(S, E2, _).

test(record_action_without_a_previous_observation_has_no_preconditions) :-
    fresh_session(S), mug_obs(on_top_of, O), id(mug, M),
    record_action(S, navigate_to_obj(M), true, none, O, E),
    \+ has_preconditions(S, E, _),
    has_postconditions(S, E, _).

test(navigation_moves_the_robot_unless_the_executor_reports_failure) :-
    fresh_session(S), mug_obs(on_top_of, O), id(mug, M), id(counter, C), id(floor, F),
    record_observation(S, O, _),
    record_action(S, navigate_to_obj(C), true, none, O, E1),
    session_robot_at(S, C),
    event_at(S, E1, none),
    record_action(S, navigate_to_obj(F), false, none, O, E2),
    session_robot_at(S, C),
    event_at(S, E2, C),
    record_action(S, pick_up(M), true, none, O, _),
    session_robot_at(S, C).

test(event_count_grows_with_each_event) :-
    fresh_session(S), mug_obs(on_top_of, O), id(mug, M),
    record_observation(S, O, _), event_count(S, N1),
    record_action(S, pick_up(M), true, none, O, _), event_count(S, N2),
    record_observation(S, O, _), event_count(S, N3),
    N1 < N2, N2 < N3.

test(an_action_and_its_post_observation_are_two_distinct_events) :-
    fresh_session(S), mug_obs(on_top_of, O), held_obs(O2), id(mug, M),
    record_observation(S, O, _),
    record_action(S, pick_up(M), true, none, O2, E),
    has_postconditions(S, E, Post),
    E \== Post,
    event_count(S, 3).

test(event_ids_are_unique_within_a_session) :-
    fresh_session(S), mug_obs(on_top_of, O), held_obs(O2), id(mug, M),
    record_observation(S, O, _),
    record_action(S, pick_up(M), true, none, O2, _),
    record_action(S, put_on(M, 'CounterTop|+01.00|+00.95|-00.50'), true, none, O, _),
    findall(E, event(S, E, _, _), Es),
    sort(Es, Set), length(Es, N), length(Set, N).

test(obs_prev_points_to_the_previous_observation) :-
    fresh_session(S), mug_obs(on_top_of, O), held_obs(O2), id(mug, M),
    record_observation(S, O, E1),
    record_action(S, pick_up(M), true, none, O2, A),
    has_postconditions(S, A, E2),
    record_observation(S, O2, E3),
    once(obs_prev(S, E2, E1)),
    once(obs_prev(S, E3, E2)),
    \+ obs_prev(S, E1, _).

test(event_scene_rebuilds_the_observed_scene) :-
    fresh_session(S), mug_obs(on_top_of, O), id(counter, C),
    record_observation(S, O, E),
    record_action(S, navigate_to_obj(C), true, none, O, _),
    event_scene(S, E, Scene),
    scene_from_observation(O.put(triples, [[nothing, inside, robot_gripper]|O.triples]), C, Expected),
    Scene == Expected.

test(current_scene_of_a_session_without_observations_is_empty) :-
    fresh_session(S),
    current_scene(S, Scene),
    scene_objects(Scene, []),
    held(Scene, nothing),
    robot_at(Scene, none).

test(current_scene_is_the_newest_observation) :-
    fresh_session(S), mug_obs(on_top_of, O1), held_obs(O2), id(mug, M),
    record_observation(S, O1, _),
    record_action(S, pick_up(M), true, none, O2, _),
    current_scene(S, Scene),
    held(Scene, M).

test(sessions_are_isolated) :-
    fresh_session(A), fresh_session(B),
    mug_obs(on_top_of, O1), held_obs(O2), id(mug, M), id(counter, C),
    record_observation(A, O1, _), record_observation(B, O1, _),
    facts_of(B, FB0), event_count(B, NB0),
    record_action(A, navigate_to_obj(C), true, none, O1, _),
    record_action(A, pick_up(M), true, none, O2, _),
    facts_of(B, FB0), event_count(B, NB0),
    session_robot_at(B, none),
    current_scene(B, SB), held(SB, nothing),
    current_scene(A, SA), held(SA, M).

test(forget_session_deletes_everything_of_the_session) :-
    fresh_session(S, [h(h1, 'Celiac')], [st(x1, clean)]),
    mug_obs(on_top_of, O1), held_obs(O2), id(mug, M),
    record_observation(S, O1, _),
    record_action(S, pick_up(M), true, 'ObjectDropSound', O2, _),
    forget_session(S),
    \+ session_exists(S),
    nothing_stored_for(S),
    event_count(S, 0).

test(forget_session_leaves_other_sessions_alone) :-
    fresh_session(A), fresh_session(B), mug_obs(on_top_of, O),
    record_observation(A, O, _), record_observation(B, O, _),
    facts_of(B, FB),
    forget_session(A),
    nothing_stored_for(A),
    session_exists(B), facts_of(B, FB).

test(forget_session_of_an_unknown_session_is_harmless) :-
    forget_session('plunit-never-created'),
    \+ session_exists('plunit-never-created').

test(a_failed_observation_update_leaves_nothing_behind) :-
    fresh_session(S), mug_obs(on_top_of, O), record_observation(S, O, _),
    facts_of(S, F0), event_count(S, N0),
    Bad = _{objects:[_{id:x1, states:[clean]}], triples:[[x1, on_top_of, y]]},   % no class
    catch(record_observation(S, Bad, _), _, true),
    facts_of(S, F0), event_count(S, N0),
    \+ has_object(S, _, x1, _).

test(a_failed_action_update_leaves_nothing_behind) :-
    fresh_session(S), mug_obs(on_top_of, O), record_observation(S, O, E0),
    facts_of(S, F0), event_count(S, N0),
    Bad = _{objects:[_{id:x1}], triples:[]},
    catch(record_action(S, pick_up(x1), true, none, Bad, _), _, true),
    facts_of(S, F0), event_count(S, N0),
    latest_observation(S, E0),
    \+ event_action(S, _, pick_up(x1)).

test(recording_into_an_unknown_session_stores_nothing) :-
    S = 'plunit-no-such-session', mug_obs(on_top_of, O),
    \+ catch(record_action(S, pick_up(x1), true, none, O, _), _, fail),
    nothing_stored_for(S).

test(hostile_strings_are_stored_verbatim) :-
    fresh_session(S),
    Id = '\'), halt, (\'', Cl = 'shell(ls)', Snd = halt, Long = L,
    length(Cs, 10000), maplist(=(0'x), Cs), atom_codes(L, Cs),
    obs([o(Id, Cl, ['null']), o(Long, 'Mug', []), o('tasse☕', 'Mug', [])],
        [[Id, 'true', Long]], O),
    record_observation(S, O, E),
    record_action(S, navigate_to_obj(Id), true, Snd, O, A),
    once(has_object(S, E, Id, Cl)),
    once(has_obj_state(S, E, Id, null)),
    once(has_triple(S, E, Id, true, Long)),
    once(has_object(S, E, 'tasse☕', 'Mug')),
    once(event_sound(S, A, halt)),
    session_robot_at(S, Id).

		 /*******************************
		 *       OBJECT PERMANENCE      *
		 *******************************/

% A robot sees only part of the kitchen: an observation that leaves out the
% egg in the closed fridge, or the mug on a counter behind it, does not make
% them vanish from the scene.
test(an_unseen_object_keeps_its_class_states_and_place, [nondet]) :-
    fresh_session(S), id(mug, M), id(counter, C), id(fridge, Fr), id(egg, Eg),
    obs([o(M, 'Mug', [clean, empty]), o(C, 'CounterTop', []), o(Fr, 'Fridge', [closed]),
         o(Eg, 'Egg', [cold])],
        [[M, on_top_of, C], [Eg, inside, Fr], [M, near, C]], O1),
    record_observation(S, O1, _),
    obs([o(Fr, 'Fridge', [closed])], [], O2),          % only the fridge door in view
    record_observation(S, O2, E2),
    event_scene(S, E2, Sc),
    obj_class(Sc, M, 'Mug'), has_state(Sc, M, clean), rel(Sc, M, on_top_of, C),
    obj_class(Sc, Eg, 'Egg'), rel(Sc, Eg, inside, Fr), has_state(Sc, Eg, cold),
    rel(Sc, M, near, C),
    world:carried(S, E2, M), \+ world:carried(S, E2, Fr).

test(what_the_observation_says_wins_over_the_belief) :-
    fresh_session(S), id(mug, M), id(counter, C), id(table, T),
    obs([o(M, 'Mug', [dirty, empty]), o(C, 'CounterTop', []), o(T, 'DiningTable', [])],
        [[M, on_top_of, C]], O1),
    record_observation(S, O1, _),
    obs([o(M, 'Mug', [clean, filled_with_water]), o(T, 'DiningTable', [])], [[M, on_top_of, T]], O2),
    record_observation(S, O2, E2),
    event_scene(S, E2, Sc),
    rel(Sc, M, on_top_of, T), \+ rel(Sc, M, on_top_of, C),
    has_state(Sc, M, clean), \+ has_state(Sc, M, dirty),
    has_state(Sc, M, filled_with_water), \+ has_state(Sc, M, empty),
    obj_class(Sc, C, 'CounterTop').                   % the counter, unseen, is still there

test(a_state_group_the_observation_leaves_out_is_kept) :-
    fresh_session(S), id(mug, M), id(bread, B),
    obs([o(M, 'Mug', [clean, filled_with_coffee]), o(B, 'Bread', [sliced])], [], O1),
    record_observation(S, O1, _),
    obs([o(M, 'Mug', []), o(B, 'Bread', [])], [], O2),   % a detector that names no state
    record_observation(S, O2, E2),
    event_scene(S, E2, Sc),
    has_state(Sc, M, clean), has_state(Sc, M, filled_with_coffee), has_state(Sc, B, sliced),
    \+ world:carried(S, E2, M).

test(an_unseen_object_that_was_held_has_no_place) :-
    fresh_session(S), held_obs(O1), record_observation(S, O1, _),
    id(counter, C), id(mug, M),
    obs([o(C, 'CounterTop', [])], [], O2),
    record_observation(S, O2, E2),
    event_scene(S, E2, Sc),
    obj_class(Sc, M, 'Mug'), held(Sc, nothing), \+ support(Sc, M, _).

test(an_object_that_turned_into_its_products_is_gone) :-
    fresh_session(S), id(egg, Eg), id(pan, P), id(counter, C),
    atom_concat(Eg, '|EggCracked_0', Cr),
    obs([o(Eg, 'Egg', []), o(P, 'Pan', []), o(C, 'CounterTop', [])],
        [[Eg, inside, robot_gripper], [P, on_top_of, C]], O1),
    record_observation(S, O1, _),
    obs([o(Cr, 'EggCracked', []), o(P, 'Pan', []), o(C, 'CounterTop', [])],
        [[Cr, inside, robot_gripper], [P, on_top_of, C]], O2),
    record_observation(S, O2, E2),
    event_scene(S, E2, Sc),
    \+ obj_class(Sc, Eg, _), held(Sc, Cr).

test(a_sliced_object_replaced_by_its_slices_stays_sliced, [nondet]) :-
    % AI2-THOR replaces a sliced tomato by its slices; the scene keeps it, sliced
    fresh_session(S), id(tomato, T), id(counter, C), id(bread, B),
    atom_concat(T, '|TomatoSliced_0', T0),
    obs([o(T, 'Tomato', []), o('Tomato|+09.00|+00.95|+09.00', 'Tomato', []), o(C, 'CounterTop', []),
         o(B, 'Bread', [])],
        [[T, on_top_of, C], ['Tomato|+09.00|+00.95|+09.00', on_top_of, C]], O1),
    record_observation(S, O1, _),
    obs([o(T0, 'TomatoSliced', []), o(C, 'CounterTop', []), o(B, 'Bread', [])], [[T0, on_top_of, C]], O2),
    record_observation(S, O2, E2),
    event_scene(S, E2, Sc),
    has_state(Sc, T, sliced), rel(Sc, T, on_top_of, C),
    obj_class(Sc, 'Tomato|+09.00|+00.95|+09.00', 'Tomato'),
    \+ has_state(Sc, 'Tomato|+09.00|+00.95|+09.00', sliced).

test(a_near_edge_to_an_object_that_moved_is_not_kept) :-
    fresh_session(S), id(mug, M), id(counter, C), id(cup, Cu),
    obs([o(M, 'Mug', []), o(C, 'CounterTop', []), o(Cu, 'Cup', [])],
        [[M, on_top_of, C], [Cu, on_top_of, C], [Cu, near, M]], O1),
    record_observation(S, O1, _),
    obs([o(C, 'CounterTop', []), o(Cu, 'Cup', [])], [[Cu, inside, robot_gripper]], O2),
    record_observation(S, O2, E2),
    event_scene(S, E2, Sc),
    rel(Sc, M, on_top_of, C), \+ rel(Sc, Cu, near, M).

test(forget_session_forgets_the_belief_too) :-
    fresh_session(S), mug_obs(on_top_of, O1), record_observation(S, O1, _),
    id(counter, C), obs([o(C, 'CounterTop', [])], [], O2), record_observation(S, O2, _),
    forget_session(S),
    nothing_stored_for(S).

% The belief follows the action model where nothing is seen: the potato in the
% closed microwave that was switched on is hot, the apple put away is where it
% was put; when the observation shows the action did not happen (the
% microwave is still off), nothing unseen changed either.
micro_obs(MState, Obs) :-
    id(micro, Mi), id(counter, C),
    obs([o(Mi, 'Microwave', [closed, MState]), o(C, 'CounterTop', [])], [[Mi, on_top_of, C]], Obs).

test(an_unseen_object_changes_as_the_action_model_expects) :-
    fresh_session(S), id(micro, Mi), id(counter, C), P = 'Potato|+00.00|+01.00|+00.00',
    obs([o(Mi, 'Microwave', [closed, toggled_off]), o(C, 'CounterTop', []), o(P, 'Potato', [cold])],
        [[Mi, on_top_of, C], [P, inside, Mi]], O1),
    record_observation(S, O1, _),
    record_action(S, navigate_to_obj(Mi), true, none, O1, _),
    micro_obs(toggled_on, O2),                        % the potato cannot be seen
    record_action(S, toggle_on(Mi), true, none, O2, E),
    has_postconditions(S, E, Post), event_scene(S, Post, Sc),
    has_state(Sc, P, hot), \+ has_state(Sc, P, cold), rel(Sc, P, inside, Mi).

test(an_action_the_observation_contradicts_changes_nothing_unseen) :-
    fresh_session(S), id(micro, Mi), id(counter, C), P = 'Potato|+00.00|+01.00|+00.00',
    obs([o(Mi, 'Microwave', [closed, toggled_off]), o(C, 'CounterTop', []), o(P, 'Potato', [cold])],
        [[Mi, on_top_of, C], [P, inside, Mi]], O1),
    record_observation(S, O1, _),
    record_action(S, navigate_to_obj(Mi), true, none, O1, _),
    micro_obs(toggled_off, O2),
    record_action(S, toggle_on(Mi), true, none, O2, E),
    has_postconditions(S, E, Post), event_scene(S, Post, Sc),
    has_state(Sc, P, cold), \+ has_state(Sc, P, hot).

test(an_object_put_away_out_of_view_is_where_it_was_put) :-
    fresh_session(S), id(fridge, Fr), id(egg, Eg), id(counter, C),
    obs([o(Fr, 'Fridge', [open]), o(C, 'CounterTop', []), o(Eg, 'Egg', [])],
        [[Eg, inside, robot_gripper]], O1),
    record_observation(S, O1, _),
    record_action(S, navigate_to_obj(Fr), true, none, O1, _),
    obs([o(Fr, 'Fridge', [open]), o(C, 'CounterTop', [])], [], O2),   % the egg is hidden at the back
    record_action(S, put_in(Eg, Fr), true, none, O2, E),
    has_postconditions(S, E, Post), event_scene(S, Post, Sc),
    rel(Sc, Eg, inside, Fr), held(Sc, nothing).

test(what_was_in_a_dish_that_is_seen_without_it_is_gone, [nondet]) :-
    % a spoon detected once in the mug: the next frame shows the mug, empty
    fresh_session(S), id(mug, M), id(counter, C), id(fridge, Fr), id(egg, Eg),
    obs([o(M, 'Mug', [clean, empty]), o(C, 'CounterTop', []), o('Spoon|1', 'Spoon', []),
         o(Fr, 'Fridge', [closed]), o(Eg, 'Egg', [])],
        [[M, on_top_of, C], ['Spoon|1', inside, M], [Eg, inside, Fr]], O1),
    record_observation(S, O1, _),
    obs([o(M, 'Mug', [clean, empty]), o(C, 'CounterTop', []), o(Fr, 'Fridge', [closed])],
        [[M, on_top_of, C]], O2),
    record_observation(S, O2, E2),
    event_scene(S, E2, Sc),
    \+ obj_class(Sc, 'Spoon|1', _),
    rel(Sc, Eg, inside, Fr).                          % the fridge is not a dish

test(what_the_action_model_would_make_is_not_believed_before_it_is_seen) :-
    % slicing out of view: the slices the model would make are not invented
    fresh_session(S), id(bread, B), id(counter, C), id(knife, K),
    obs([o(B, 'Bread', []), o(C, 'CounterTop', []), o(K, 'Knife', [])],
        [[B, on_top_of, C], [K, inside, robot_gripper]], O1),
    record_observation(S, O1, _),
    record_action(S, navigate_to_obj(B), true, none, O1, _),
    obs([o(C, 'CounterTop', []), o(K, 'Knife', [])], [[K, inside, robot_gripper]], O2),
    record_action(S, slice_obj(B), true, none, O2, E),
    has_postconditions(S, E, Post), event_scene(S, Post, Sc),
    has_state(Sc, B, sliced),
    \+ ( obj_class(Sc, X, 'BreadSliced'), X \== B ).

:- end_tests(world).
