/*  plunit: prolog/scene_state.pl, the scene-state term an observation becomes.
*/
:- use_module(support).
:- use_module(recover_prolog(scene_state)).

:- begin_tests(scene_state).

% A small station layout with AI2-THOR style ids: a plate with a tomato on a
% counter, a pan on a burner with an egg in it, a pot with an egg inside a
% closed fridge, a faucet near a sink, a cup blocking a mug.
ss(Name, Id) :- ss_id(Name, Id).
ss_id(counter, 'CounterTop|+01.00|+00.95|-00.50').
ss_id(plate,   'Plate|+01.10|+00.96|-00.40').
ss_id(tomato,  'Tomato|+01.12|+00.99|-00.41').
ss_id(burner,  'StoveBurner|-00.04|+00.92|-02.37').
ss_id(pan,     'Pan|+00.00|+00.90|-02.40').
ss_id(egg,     'Egg|+00.01|+00.95|-02.40').
ss_id(fridge,  'Fridge|-02.10|+00.00|+01.07').
ss_id(pot,     'Pot|-02.05|+00.70|+01.05').
ss_id(egg2,    'Egg|-02.05|+00.75|+01.05').
ss_id(sink,    'Sink|-00.70|+00.93|-02.10|SinkBasin').
ss_id(faucet,  'Faucet|-00.70|+01.10|-02.35').
ss_id(mug,     'Mug|+01.20|+00.90|-00.30').
ss_id(cup,     'Cup|+01.25|+00.90|-00.20').
ss_id(knife,   'Knife|+00.50|+00.91|-00.40').

layout_obs(FridgeState, Held, Obs) :-
    maplist(ss, [counter, plate, tomato, burner, pan, egg, fridge, pot, egg2, sink, faucet, mug, cup, knife],
            [Ct, Pl, To, Bu, Pa, Eg, Fr, Po, Eg2, Sk, Fc, Mu, Cu, Kn]),
    Objs = [ o(Ct, 'CounterTop', []), o(Pl, 'Plate', [clean]), o(To, 'Tomato', [clean]),
             o(Bu, 'StoveBurner', [toggled_off]), o(Pa, 'Pan', [clean]), o(Eg, 'Egg', []),
             o(Fr, 'Fridge', [FridgeState]), o(Po, 'Pot', [clean, filled_with_water]), o(Eg2, 'Egg', []),
             o(Sk, 'SinkBasin', []), o(Fc, 'Faucet', [toggled_off]),
             o(Mu, 'Mug', [dirty, empty]), o(Cu, 'Cup', [clean, empty]), o(Kn, 'Knife', []) ],
    Ts0 = [ [Pl, on_top_of, Ct], [To, on_top_of, Pl], [Pa, on_top_of, Bu], [Eg, inside, Pa],
            [Po, inside, Fr], [Eg2, inside, Po], [Fc, near, Sk], [Mu, on_top_of, Ct],
            [Cu, on_top_of, Ct], [Cu, blocking, Mu] ],
    (   Held == nothing -> Ts = [[nothing, inside, robot_gripper]|Ts0]
    ;   Held == none -> Ts = Ts0                      % no gripper triple at all
    ;   Ts = [[Held, inside, robot_gripper]|Ts0]
    ),
    obs(Objs, Ts, Obs).

layout(At, Scene) :- layout(closed, nothing, At, Scene).
layout(FridgeState, Held, At, Scene) :-
    layout_obs(FridgeState, Held, Obs),
    scene_from_observation(Obs, At, Scene).

test(scene_objects_are_sorted_id_class_pairs) :-
    layout(none, S),
    scene_objects(S, Pairs),
    msort(Pairs, Sorted), Pairs == Sorted,
    ss(mug, M), memberchk(M-'Mug', Pairs),
    length(Pairs, 14).

test(held_comes_from_the_gripper_triple, H == K) :-
    ss(knife, K),
    layout(closed, K, none, S), held(S, H).

test(an_explicit_empty_gripper_triple_means_nothing_held, H == nothing) :-
    layout(closed, nothing, none, S), held(S, H).

test(no_gripper_triple_means_nothing_held, H == nothing) :-
    layout(closed, none, none, S), held(S, H).

test(the_gripper_edge_is_not_a_stored_relation) :-
    ss(knife, K),
    layout(closed, K, none, scene(_, Rels, _, _, _)),
    \+ memberchk(r(_, inside, robot_gripper), Rels),
    \+ memberchk(r(nothing, _, _), Rels).

test(rel_answers_the_gripper_edge_from_held) :-
    ss(knife, K),
    layout(closed, K, none, S),
    once(rel(S, K, inside, robot_gripper)),
    layout(closed, nothing, none, S2),
    \+ rel(S2, _, inside, robot_gripper).

test(robot_at_is_the_given_location, A == X) :-
    ss(burner, X), layout(X, S), robot_at(S, A).

test(obj_class_looks_up_and_enumerates) :-
    layout(none, S), ss(pan, P),
    obj_class(S, P, C), C == 'Pan',
    findall(I, obj_class(S, I, 'Egg'), Eggs), length(Eggs, 2),
    \+ obj_class(S, 'Pan|nope', _).

test(has_state_checks_and_enumerates) :-
    layout(none, S), ss(mug, M),
    has_state(S, M, dirty),
    \+ has_state(S, M, clean),
    findall(St, has_state(S, M, St), Sts), msort(Sts, [dirty, empty]).

test(obj_prop_reads_the_class_properties) :-
    layout(none, S), ss(fridge, F), ss(counter, C),
    once(obj_prop(S, F, 'Openable')),
    \+ obj_prop(S, C, 'Openable'),
    \+ obj_prop(S, 'not-in-scene', 'Openable').

test(support_is_the_receptacle_an_object_stands_in_or_on) :-
    layout(none, S), ss(tomato, T), ss(plate, P), ss(egg, E), ss(pan, Pa), ss(counter, C),
    support(S, T, P), support(S, E, Pa),
    \+ support(S, C, _).

test(reachable_the_navigation_target) :-
    ss(burner, B), layout(B, S), reachable(S, B).

test(reachable_what_stands_transitively_on_the_target) :-
    ss(counter, C), ss(plate, P), ss(tomato, T),
    layout(C, S),
    reachable(S, P),
    reachable(S, T).                  % tomato on plate on counter

test(reachable_the_receptacle_of_the_target) :-
    ss(pan, P), ss(burner, B), layout(P, S), reachable(S, B).

test(reachable_what_the_observation_relates_by_near_both_ways) :-
    ss(sink, Sk), ss(faucet, F),
    layout(Sk, S1), reachable(S1, F),
    layout(F, S2), reachable(S2, Sk).

test(reachable_the_held_object_from_anywhere) :-
    ss(knife, K), ss(fridge, F),
    layout(closed, K, F, S), reachable(S, K).

test(not_reachable_before_any_navigation) :-
    ss(mug, M), layout(none, S), \+ reachable(S, M).

test(not_reachable_another_station) :-
    ss(counter, C), ss(burner, B), ss(egg, E), ss(sink, Sk),
    layout(C, S),
    \+ reachable(S, B), \+ reachable(S, E), \+ reachable(S, Sk).

test(not_reachable_a_sibling_on_the_same_receptacle_without_near) :-
    % at the tomato: the mug on the same counter is not reachable, the plate
    % under the tomato and the counter under the plate are only reached directly
    ss(tomato, T), ss(mug, M), ss(plate, P),
    layout(T, S),
    reachable(S, P),
    \+ reachable(S, M).

test(enclosing_closed_finds_the_closed_receptacle_transitively, R == F) :-
    ss(fridge, F), ss(egg2, E), layout(none, S),
    enclosing_closed(S, E, R).        % egg in a pot in the closed fridge

test(enclosing_closed_direct, R == F) :-
    ss(fridge, F), ss(pot, P), layout(none, S),
    enclosing_closed(S, P, R).

test(enclosing_closed_fails_when_the_fridge_is_open) :-
    ss(egg2, E), layout(open, nothing, none, S),
    \+ enclosing_closed(S, E, _).

test(enclosing_closed_ignores_receptacles_that_are_not_openable) :-
    ss(egg, E), layout(none, S),     % egg in a pan: pans do not close
    \+ enclosing_closed(S, E, _).

test(blocker_is_read_from_blocking_triples, B == C) :-
    ss(mug, M), ss(cup, C), layout(none, S),
    blocker(S, M, B).

test(blocker_none_for_a_free_object) :-
    ss(tomato, T), layout(none, S), \+ blocker(S, T, _).

test(occupant_of_a_single_slot_receptacle, O == P) :-
    ss(burner, B), ss(pan, P), layout(none, S),
    occupant(S, B, none, O).

test(occupant_ignores_the_object_being_put) :-
    ss(burner, B), ss(pan, P), layout(none, S),
    \+ occupant(S, B, P, _).

test(occupant_only_for_single_slot_receptacles) :-
    ss(counter, C), layout(none, S),
    \+ occupant(S, C, none, _).

test(contents_are_two_levels_deep, Items == [E, P]) :-
    ss(burner, B), ss(pan, P), ss(egg, E), layout(none, S),
    contents(S, B, Items0), msort(Items0, Items1),
    msort([E, P], Items), Items1 == Items.

test(contents_of_an_empty_receptacle, Items == []) :-
    ss(sink, Sk), layout(none, S), contents(S, Sk, Items).

test(liquid_and_is_filled) :-
    ss(pot, P), ss(mug, M), layout(none, S),
    liquid(S, P, L), L == water,
    is_filled(S, P),
    \+ is_filled(S, M).

test(set_states_replaces_states) :-
    ss(mug, M), layout(none, S0),
    set_states(S0, M, [dirty], [clean], S),
    has_state(S, M, clean), \+ has_state(S, M, dirty), has_state(S, M, empty).

test(put_rel_adds_an_edge) :-
    ss(mug, M), ss(sink, Sk), layout(none, S0),
    put_rel(S0, M, inside, Sk, S),
    once(rel(S, M, inside, Sk)).

test(remove_rels_of_forgets_placement_near_and_blocking_of_the_moved_object) :-
    ss(mug, M), ss(cup, C), ss(counter, Ct), ss(sink, Sk), ss(faucet, F),
    layout(none, S0),
    remove_rels_of(S0, C, S1),
    \+ rel(S1, C, on_top_of, Ct),
    \+ rel(S1, C, blocking, M),        % the cup no longer blocks once moved
    once(rel(S1, M, on_top_of, Ct)),   % the others stay
    remove_rels_of(S1, Sk, S2),
    \+ rel(S2, F, near, Sk).

test(set_held_and_set_at) :-
    ss(knife, K), ss(counter, C), layout(none, S0),
    set_held(S0, K, S1), held(S1, K),
    set_at(S1, C, S2), robot_at(S2, C).

test(add_object_and_remove_object) :-
    ss(counter, C), layout(none, S0),
    add_object(S0, 'x1', 'Egg', S1),
    obj_class(S1, x1, 'Egg'),
    put_rel(S1, x1, on_top_of, C, S2),
    set_states(S2, x1, [], [cooked], S3),
    set_held(S3, x1, S4), set_at(S4, x1, S5),
    remove_object(S5, x1, S6),
    \+ obj_class(S6, x1, _), \+ rel(S6, x1, _, _), \+ has_state(S6, x1, _),
    held(S6, nothing), robot_at(S6, none).

test(placement_relation_inside_containers_on_top_of_surfaces) :-
    placement_relation('Fridge', inside),
    placement_relation('SinkBasin', inside),
    placement_relation('CoffeeMachine', inside),
    placement_relation('Mug', inside),
    placement_relation('CounterTop', on_top_of),
    placement_relation('StoveBurner', on_top_of),
    placement_relation('NoSuchClass', on_top_of).

test(scene_to_dict_round_trips_through_scene_from_observation) :-
    ss(knife, K), ss(counter, C),
    layout(closed, K, C, S),
    scene_to_dict(S, D),
    D.held == K, D.at == C,
    memberchk([K, inside, robot_gripper], D.triples),
    scene_from_observation(_{objects:D.objects, triples:D.triples}, C, S2),
    S2 == S.

test(scene_to_dict_writes_the_empty_gripper_triple) :-
    layout(none, S), scene_to_dict(S, D),
    memberchk([nothing, inside, robot_gripper], D.triples).

test(hostile_ids_are_kept_verbatim_as_atoms) :-
    Ids = ['), halt, (', 'shell(ls)', 'x1', 'tasse_à_café☕', 'null', 'true', '\'quoted\'', ''],
    findall(o(I, 'Mug', [clean]), member(I, Ids), Os),
    findall([I, on_top_of, 'CounterTop|1'], member(I, Ids), Ts),
    obs([o('CounterTop|1', 'CounterTop', []) | Os], [['shell(ls)', inside, robot_gripper] | Ts], Obs),
    scene_from_observation(Obs, 'tasse_à_café☕', S),
    held(S, 'shell(ls)'),
    robot_at(S, 'tasse_à_café☕'),
    forall(member(I, Ids), ( obj_class(S, I, 'Mug'), has_state(S, I, clean) )),
    reachable(S, 'tasse_à_café☕'),
    once(rel(S, '), halt, (', on_top_of, 'CounterTop|1')).

test(the_faucet_of_a_sink_is_reached_from_it_when_no_near_says_which) :-
    scene_from_observation(_{objects:[_{id:'Sink|1|SinkBasin', class:'SinkBasin', states:[]},
                                      _{id:'Faucet|1', class:'Faucet', states:[toggled_off]}],
                             triples:[]}, 'Sink|1|SinkBasin', S),
    reachable(S, 'Faucet|1').

test(a_near_relation_decides_which_faucet_a_sink_has) :-
    scene_from_observation(_{objects:[_{id:b1, class:'SinkBasin', states:[]}, _{id:b2, class:'SinkBasin', states:[]},
                                      _{id:f1, class:'Faucet', states:[]}, _{id:f2, class:'Faucet', states:[]}],
                             triples:[[f1, near, b1], [f2, near, b2]]}, b1, S),
    reachable(S, f1), \+ reachable(S, f2).

test(a_faucet_near_only_a_cup_is_still_the_faucet_of_its_sink) :-
    % a noisy scene graph lost the faucet-basin edge but kept one to a cup
    scene_from_observation(_{objects:[_{id:'Sink|1', class:'Sink', states:[]},
                                      _{id:'Sink|1|SinkBasin', class:'SinkBasin', states:[]},
                                      _{id:'Faucet|1', class:'Faucet', states:[toggled_off]},
                                      _{id:'Cup|1', class:'Cup', states:[]}],
                             triples:[['Sink|1|SinkBasin', inside, 'Sink|1'], ['Faucet|1', near, 'Cup|1'],
                                      ['Faucet|1', near, 'Sink|1']]},
                          'Sink|1|SinkBasin', S),
    reachable(S, 'Faucet|1').

:- end_tests(scene_state).
