/** <module> Shared helpers of the plunit suites

Loading this module points the `recover_ontology` search path at the
fixture ontology (`fixtures/ontothor.pl`, compiled from `fixtures/ontothor.ttl`) *before* `prolog/load.pl`
is loaded, so every suite runs against the same small, known ontology and
never against the compiled OntoThor.

The helpers build observations from compact terms, drive a session through
the world module the way the service does (record the action and the
observation after it, then run the failure rules on the newest event), and
simulate a clean execution of a plan with the action model itself (the
post-observation of every step is what a world that obeys the action model
would report), optionally with injected faults (a drop, an action with no
effect).

Scenes use ids that are NOT the ids of the 12 tasks: AI2-THOR style ids
(`Mug|+01.20|+00.90|-00.30`), short ids (`x1`) and unicode ids, because the
rules must speak of classes, never of particular objects.
*/
:- module(test_support,
          [ o/4,                 % +Id, +Class, +States, -ObjDict
            obs/3,               % +Objects, +Triples, -ObsDict
            fresh_session/1,     % -S
            fresh_session/3,     % -S, +Humans, +Goals
            start/4,             % -S, +Humans, +Goals, +Obs
            act/5,               % +S, +Action, +ObsAfter, +Plan, -Failures
            act/7,               % +S, +Action, +Reported, +Sound, +ObsAfter, +Plan, -Failures
            look/4,              % +S, +Obs, +Plan, -Failures
            check_plan/3,        % +S, +Plan, -Failures
            classes/2,           % +Failures, -SortedClasses
            failure_of/3,        % +Class, +Failures, -failure(C,Expl,Ev,Info)
            mentions/2,          % +Text, +Id
            evidence_has/2,      % +Evidence, +PartialDict
            simulate/4,          % +S, +Plan, +Faults, -Steps
            run_to/6,            % +S, +Plan, +K, +Faults, -FailuresAtK, -Rest
            sim_post/3,          % +S, +Action, -ObsDict
            scene_obs/2,         % +Scene, -ObsDict
            recovery_for/3,      % +S, +Plan, -Recovery  (for the failures of the newest verdict)
            recover_failures/4,  % +S, +Plan, +Failures, -Recovery
            api/2,               % +RequestDict, -ResponseDict
            api_text/2,          % +RequestDict, -ResponseText
            kitchen/1,           % -Objects (o/3 terms) for the standard fixture kitchen
            kitchen_triples/1,   % -Triples
            kitchen_obs/1,       % -ObsDict
            kitchen_obs/3,       % +ExtraObjects, +ExtraTriples, -ObsDict
            id/2,                % +Role, -Id  the ids of the fixture kitchen
            coffee_plan/1,       % -Plan  make coffee in the kitchen (clean, 9 steps)
            coffee_goals/1,      % -Goals
            egg_plan/1, egg_goals/1,
            wash_plan/1,
            sandwich_plan/1, sandwich_goals/1,
            microwave_plan/1, microwave_goals/1,
            kitchen_obs/2,       % +Changes, -ObsDict
            role_or_id/2
          ]).
:- prolog_load_context(directory, Dir),
   atom_concat(Dir, '/fixtures', Fix),
   (   user:file_search_path(recover_ontology, Fix0)
   ->  (   Fix0 == Fix -> true
       ;   throw(error(permission_error(load, ontology, Fix0),
                       context(test_support, 'load the fixture ontology before prolog/load.pl')))
       )
   ;   asserta(user:file_search_path(recover_ontology, Fix))
   ),
   atom_concat(Dir, '/../../prolog', P0),
   absolute_file_name(P0, P, [file_type(directory)]),
   (   user:file_search_path(recover_prolog, P) -> true
   ;   assertz(user:file_search_path(recover_prolog, P))
   ).
:- ensure_loaded(recover_prolog(load)).
:- use_module(recover_prolog(world)).
:- use_module(recover_prolog(scene_state)).
:- use_module(recover_prolog(action_model)).
:- use_module(recover_prolog(failure_rules)).
:- use_module(recover_prolog(recovery)).
:- use_module(recover_prolog(recover), [api_call/2]).
:- use_module(library(http/json), [atom_json_dict/3]).
:- use_module(library(lists)).
:- use_module(library(apply)).

:- dynamic sid_counter/1.
sid_counter(0).

		 /*******************************
		 *         OBSERVATIONS         *
		 *******************************/

%! o(+Id, +Class, +States, -Dict) is det.
o(Id, C, Ss, _{id:Id, class:C, states:Ss}).

%! obs(+Objects, +Triples, -Obs) is det.
%  Objects: o(Id, Class, States) terms or ready dicts; Triples: [S,P,O] lists or
%  t(S,P,O) terms.  No gripper triple means an empty gripper (the service infers it).
obs(Os, Ts, _{objects:ODs, triples:TLs}) :-
    maplist(obj_dict, Os, ODs),
    maplist(triple_list, Ts, TLs).

obj_dict(o(I, C, S), D) :- !, o(I, C, S, D).
obj_dict(D, D) :- is_dict(D).
triple_list(t(S, P, O), [S, P, O]) :- !.
triple_list(L, L).

		 /*******************************
		 *           SESSIONS           *
		 *******************************/

%! fresh_session(-S) is det.
%  A new, empty session with a unique id (not a task id).
fresh_session(S) :- fresh_session(S, [], []).
fresh_session(S, Humans, Goals) :-
    retract(sid_counter(N0)), N is N0 + 1, assertz(sid_counter(N)),
    format(atom(S), 'plunit-sess-~w', [N]),
    new_session(S, Humans, Goals).

%! start(-S, +Humans, +Goals, +Obs) is det.
start(S, Humans, Goals, Obs) :-
    fresh_session(S, Humans, Goals),
    record_observation(S, Obs, _).

%! act(+S, +Action, +ObsAfter, +Plan, -Failures) is det.
%  Record Action (executor reported success, no sound) with the observation after
%  it and run the failure rules with the remaining Plan.
act(S, A, Obs, Plan, Fs) :- act(S, A, true, none, Obs, Plan, Fs).
act(S, A, Rep, Snd, Obs, Plan, Fs) :-
    record_action(S, A, Rep, Snd, Obs, E),
    detect_action_event(S, E, Plan, Fs, _).

%! look(+S, +Obs, +Plan, -Failures) is det.
%  An observation without an action (monitoring).
look(S, Obs, Plan, Fs) :-
    record_observation(S, Obs, E),
    detect_observation(S, E, Plan, Fs, _).

%! check_plan(+S, +Plan, -Failures) is det.
%  The plan check of the current scene (what plan_check does).
check_plan(S, Plan, Fs) :-
    current_scene(S, Scene),
    detect_projection(S, Scene, Plan, Fs).

classes(Fs, Cs) :- findall(C, member(failure(C, _, _, _), Fs), Cs0), msort(Cs0, Cs).

failure_of(C, Fs, F) :- F = failure(C, _, _, _), memberchk(F, Fs).

%! mentions(+Text, +Id) is semidet.
%  The explanation Text mentions Id verbatim.
mentions(Text, Id) :-
    atom_string(Id, IS), sub_string(Text, _, _, _, IS), !.

%! evidence_has(+Evidence, +Partial) is semidet.
%  Some evidence dict has all the key-values of Partial.
evidence_has(Ev, Partial) :-
    member(D, Ev), is_dict(D), Partial :< D, !.

%! recovery_for(+S, +Plan, -Recovery) is det.
recover_failures(S, Plan, Fs, Rec) :-
    current_scene(S, Scene),
    session_ctx(S, Ctx),
    findall(failure(C, I), member(failure(C, _, _, I), Fs), RFs),
    recover(Scene, Plan, Ctx, RFs, Rec).
recovery_for(S, Plan, Rec) :-
    check_plan(S, Plan, Fs),
    recover_failures(S, Plan, Fs, Rec).

		 /*******************************
		 *          SIMULATION          *
		 *******************************/

%! scene_obs(+Scene, -Obs) is det.
scene_obs(Scene, _{objects:Os, triples:Ts}) :-
    scene_to_dict(Scene, D),
    Os = D.objects, Ts = D.triples.

%! sim_post(+S, +Action, -Obs) is det.
%  The observation after Action in a world that obeys the action model.  An
%  action whose preconditions are unmet changes nothing.
sim_post(S, A, Obs) :-
    current_scene(S, Scene0),
    (   unmet_precondition(A, Scene0, _) -> Scene = Scene0
    ;   apply_action(A, Scene0, Scene)
    ),
    scene_obs(Scene, Obs).

%! simulate(+S, +Plan, +Faults, -Steps) is det.
%  Execute Plan step by step as the service would (remaining plan after each
%  step), the world answering with the action model's effects.  Faults is a
%  list of K-Fault applied to step K's post-observation:
%    drop(Where, States)   the held object falls onto Where, gaining States;
%    no_effect             the world does not change;
%    reported_false        the executor reports failure (no change).
%  Steps is a list of step(K, Action, Failures).
simulate(S, Plan, Faults, Steps) :- sim_(Plan, 1, S, Faults, Steps).

%! run_to(+S, +Plan, +K, +Faults, -Failures, -Rest) is det.
%  Execute the first K steps of Plan (as simulate/4); Failures are those of
%  step K, Rest the plan that remains after it.
run_to(S, Plan, K, Faults, Fs, Rest) :-
    length(Prefix, K), append(Prefix, Rest, Plan),
    simulate(S, Plan, Faults, K, Steps),
    last(Steps, step(K, _, Fs)).

simulate(S, Plan, Faults, K, Steps) :-
    length(Prefix, K), append(Prefix, _, Plan),
    sim_k(Prefix, Plan, 1, S, Faults, Steps).

sim_k([], _, _, _, _, []).
sim_k([A|As], [A|Rem], K, S, Faults, [step(K, A, Fs)|Steps]) :-
    (   memberchk(K-Fault, Faults) -> true ; Fault = none ),
    fault_post(Fault, S, A, Obs, Rep),
    act(S, A, Rep, none, Obs, Rem, Fs),
    K1 is K + 1,
    sim_k(As, Rem, K1, S, Faults, Steps).

sim_([], _, _, _, []).
sim_([A|As], K, S, Faults, [step(K, A, Fs)|Steps]) :-
    (   memberchk(K-Fault, Faults) -> true ; Fault = none ),
    fault_post(Fault, S, A, Obs, Rep),
    act(S, A, Rep, none, Obs, As, Fs),
    K1 is K + 1,
    sim_(As, K1, S, Faults, Steps).

fault_post(none, S, A, Obs, true) :- sim_post(S, A, Obs).
fault_post(no_effect, S, _, Obs, true) :- current_scene(S, Sc), scene_obs(Sc, Obs).
fault_post(reported_false, S, _, Obs, false) :- current_scene(S, Sc), scene_obs(Sc, Obs).
fault_post(drop(Where, States), S, A, Obs, true) :-
    current_scene(S, Sc0),
    held(Sc0, O),
    (   unmet_precondition(A, Sc0, _) -> Sc1 = Sc0 ; apply_action(A, Sc0, Sc1) ),
    remove_rels_of(Sc1, O, Sc2), set_held(Sc2, nothing, Sc3),
    put_rel(Sc3, O, on_top_of, Where, Sc4),
    ( memberchk(dirty, States) -> Remove = [clean] ; Remove = [] ),
    set_states(Sc4, O, Remove, States, Sc5),
    scene_obs(Sc5, Obs).

		 /*******************************
		 *              API             *
		 *******************************/

%! api(+Req:dict, -Resp:dict) is det.
%  Call the facade with Req as JSON text and parse the answer (strings stay
%  strings) the way Python's json module does: SWI-Prolog 9.0.4's JSON reader
%  leaves a \uD83C\uDF73 surrogate-pair escape as two code points, RFC 8259
%  readers combine them into one character, so the pairs are combined here.
api(Req, Resp) :-
    api_text(Req, Text),
    atom_json_dict(Text, Resp0, [value_string_as(string)]),
    unsurrogate(Resp0, Resp).

unsurrogate(S0, S) :- string(S0), !,
    string_codes(S0, Cs0), combine_pairs(Cs0, Cs), string_codes(S, Cs).
unsurrogate(L0, L) :- is_list(L0), !, maplist(unsurrogate, L0, L).
unsurrogate(D0, D) :- is_dict(D0), !,
    dict_pairs(D0, T, Ps0),
    findall(K-V, ( member(K-V0, Ps0), unsurrogate(V0, V) ), Ps),
    dict_pairs(D, T, Ps).
unsurrogate(X, X).

combine_pairs([H, L|T0], [C|T]) :-
    H >= 0xD800, H =< 0xDBFF, L >= 0xDC00, L =< 0xDFFF, !,
    C is 0x10000 + ((H - 0xD800) << 10) + (L - 0xDC00),
    combine_pairs(T0, T).
combine_pairs([C|T0], [C|T]) :- !, combine_pairs(T0, T).
combine_pairs([], []).
api_text(Req, Text) :-
    atom_json_dict(ReqText, Req, [width(0), as(string)]),
    api_call(ReqText, Text).

		 /*******************************
		 *        FIXTURE KITCHEN       *
		 *******************************/

%! id(+Role, -Id) is det.
%  AI2-THOR style ids of the fixture kitchen (none of them is a task id).
id(mug,      'Mug|+01.20|+00.90|-00.30').
id(mug2,     'Mug|-00.45|+00.90|+01.10').
id(cup,      'Cup|+02.30|+00.90|+00.80').
id(counter,  'CounterTop|+01.00|+00.95|-00.50').
id(counter2, 'CounterTop|-01.60|+00.95|+00.20').
id(cm,       'CoffeeMachine|-01.50|+00.90|+00.20').
id(micro,    'Microwave|-01.75|+00.90|+00.35').
id(table,    'DiningTable|+02.50|+00.00|+01.00').
id(plate,    'Plate|+02.40|+00.80|+01.20').
id(sink,     'Sink|-00.70|+00.93|-02.10|SinkBasin').
id(faucet,   'Faucet|-00.70|+01.10|-02.35').
id(floor,    'Floor|+00.00|+00.00|+00.00').
id(fridge,   'Fridge|-02.10|+00.00|+01.07').
id(egg,      'Egg|-02.00|+00.80|+01.10').
id(burner,   'StoveBurner|-00.04|+00.92|-02.37').
id(pan,      'Pan|+00.00|+00.90|-02.40').
id(garbage,  'GarbageCan|+01.80|+00.00|-02.00').
id(bread,    'Bread|+00.30|+00.98|-00.60').
id(tomato,   'Tomato|+00.10|+00.95|-00.70').
id(knife,    'Knife|+00.50|+00.91|-00.40').

%  role, class, initial states
k_obj(mug, 'Mug', [clean, empty]).
k_obj(mug2, 'Mug', [clean, empty]).
k_obj(cup, 'Cup', [clean, empty]).
k_obj(counter, 'CounterTop', []).
k_obj(counter2, 'CounterTop', []).
k_obj(cm, 'CoffeeMachine', [toggled_off]).
k_obj(micro, 'Microwave', [closed, toggled_off]).
k_obj(table, 'DiningTable', []).
k_obj(plate, 'Plate', [clean]).
k_obj(sink, 'SinkBasin', []).
k_obj(faucet, 'Faucet', [toggled_off]).
k_obj(floor, 'Floor', []).
k_obj(fridge, 'Fridge', [closed]).
k_obj(egg, 'Egg', []).
k_obj(burner, 'StoveBurner', [toggled_off]).
k_obj(pan, 'Pan', [clean]).
k_obj(garbage, 'GarbageCan', []).
k_obj(bread, 'Bread', [clean]).
k_obj(tomato, 'Tomato', [clean]).
k_obj(knife, 'Knife', []).

%  the layout: five stations more than a metre apart
k_triple(mug, on_top_of, counter).
k_triple(bread, on_top_of, counter).
k_triple(tomato, on_top_of, counter).
k_triple(knife, on_top_of, counter).
k_triple(cm, on_top_of, counter2).
k_triple(micro, on_top_of, counter2).
k_triple(mug2, on_top_of, table).
k_triple(cup, on_top_of, table).
k_triple(plate, on_top_of, table).
k_triple(faucet, near, sink).
k_triple(egg, inside, fridge).
k_triple(pan, on_top_of, burner).

kitchen(Os) :-
    findall(o(Id, C, Sts), ( k_obj(R, C, Sts), id(R, Id) ), Os).
kitchen_triples(Ts) :-
    findall([A, P, B], ( k_triple(RA, P, RB), id(RA, A), id(RB, B) ), Ts).

%! kitchen_obs(-Obs) is det.
%! kitchen_obs(+Changes, -Obs) is det.
%  The fixture kitchen, changed by a list of
%    Role-States         replace the states of a kitchen object;
%    o(Id, Class, Sts)   add an object;
%    t(S, P, O)          add a triple (roles or ids);
%    untriple(S)         drop the placement triples of S (role or id);
%    del(Role)           remove a kitchen object and its triples;
%    held(Role)          the robot holds it (its placement triples dropped).
kitchen_obs(O) :- kitchen_obs([], O).
kitchen_obs(Changes, Obs) :-
    findall(R, member(del(R), Changes), Dels),
    findall(R, member(held(R), Changes), Helds),
    findall(R, member(untriple(R), Changes), Untr0), append(Helds, Untr0, Untr1),
    maplist(role_or_id, Untr1, Untr),
    findall(o(Id, C, Sts),
            ( k_obj(R, C, Sts0), \+ memberchk(R, Dels), id(R, Id),
              ( memberchk(R-Sts1, Changes) -> Sts = Sts1 ; Sts = Sts0 ) ), Os0),
    findall(O, ( member(O, Changes), O = o(_, _, _) ), New),
    append(Os0, New, Os),
    findall([A, P, B],
            ( k_triple(RA, P, RB), \+ memberchk(RA, Dels), \+ memberchk(RB, Dels),
              id(RA, A), id(RB, B), \+ memberchk(A, Untr) ), Ts0),
    findall([A, P, B], ( member(t(A0, P, B0), Changes), role_or_id(A0, A), role_or_id(B0, B) ), Ts1),
    findall([H, inside, robot_gripper], ( member(held(R), Changes), role_or_id(R, H) ), Ts2),
    append([Ts2, Ts0, Ts1], Ts),
    obs(Os, Ts, Obs).

kitchen_obs(ExtraOs, ExtraTs, O) :-
    findall(t(A, P, B), member([A, P, B], ExtraTs), Ts),
    append(ExtraOs, Ts, Changes),
    kitchen_obs(Changes, O).

role_or_id(R, Id) :- ( atom(R), id(R, Id0) -> Id = Id0 ; Id = R ).

%! coffee_plan(-Plan) is det.
%  Make coffee: the mug from the counter into the coffee machine, brew, serve
%  on the table (9 steps).
coffee_plan([ navigate_to_obj(Mug), pick_up(Mug), navigate_to_obj(Cm),
              put_in(Mug, Cm), toggle_on(Cm), toggle_off(Cm), pick_up(Mug),
              navigate_to_obj(Tb), put_on(Mug, Tb) ]) :-
    id(mug, Mug), id(cm, Cm), id(table, Tb).

coffee_goals([st(Mug, filled_with_coffee), st(Mug, clean), r(Mug, on_top_of, Tb)]) :-
    id(mug, Mug), id(table, Tb).

%! egg_plan(-Plan) is det.
%  Fry an egg: from the closed fridge into the pan on the burner (9 steps).
%  As in REFLECT, cracking leaves the cracked egg in the gripper; it is then
%  put into the pan.
egg_plan([ navigate_to_obj(Fr), open_obj(Fr), pick_up(Eg), close_obj(Fr),
           navigate_to_obj(Pa), crack_obj(Eg), put_on(EC, Pa), toggle_on(Bu), toggle_off(Bu) ]) :-
    id(fridge, Fr), id(egg, Eg), id(pan, Pa), id(burner, Bu), atom_concat(Eg, '_cracked', EC).

egg_goals([st(EC, cooked), r(EC, on_top_of, Pa)]) :-
    id(egg, Eg), id(pan, Pa), atom_concat(Eg, '_cracked', EC).

%! wash_plan(-Plan) is det.
%  Wash the mug under the faucet and empty it (8 steps).
wash_plan([ navigate_to_obj(M), pick_up(M), navigate_to_obj(Sk), put_in(M, Sk),
            toggle_on(Fc), toggle_off(Fc), pick_up(M), pour(M, Sk) ]) :-
    id(mug, M), id(sink, Sk), id(faucet, Fc).

%! sandwich_plan(-Plan) is det.
%  Slice bread and tomato, serve one slice of each on the plate (13 steps).
sandwich_plan([ navigate_to_obj(Kn), pick_up(Kn), navigate_to_obj(Ct), slice_obj(Br),
                slice_obj(To), put_on(Kn, Ct), pick_up(BS), navigate_to_obj(Pl),
                put_on(BS, Pl), navigate_to_obj(Ct), pick_up(TS), navigate_to_obj(Pl),
                put_on(TS, Pl) ]) :-
    maplist(id, [knife, counter, bread, tomato, plate], [Kn, Ct, Br, To, Pl]),
    atom_concat(Br, '_slice_1', BS), atom_concat(To, '_slice_1', TS).

sandwich_goals([r(BS, on_top_of, Pl), r(TS, on_top_of, Pl)]) :-
    id(bread, Br), id(tomato, To), id(plate, Pl),
    atom_concat(Br, '_slice_1', BS), atom_concat(To, '_slice_1', TS).

%! microwave_plan(-Plan) is det.
%  Warm water: fill the mug at the sink, heat it in the microwave (16 steps).
microwave_plan([ navigate_to_obj(M), pick_up(M), navigate_to_obj(Sk), put_in(M, Sk),
                 toggle_on(Fc), toggle_off(Fc), pick_up(M), navigate_to_obj(Mw),
                 open_obj(Mw), put_in(M, Mw), close_obj(Mw), toggle_on(Mw),
                 toggle_off(Mw), open_obj(Mw), pick_up(M), close_obj(Mw) ]) :-
    maplist(id, [mug, sink, faucet, micro], [M, Sk, Fc, Mw]).

microwave_goals([st(M, hot), st(M, filled_with_water), r(M, inside, robot_gripper)]) :-
    id(mug, M).
