/** <module> Words: the knowledge base's terms as plain language

Explanations, recovery reasons and evidence are read by people: an unmet
precondition (`enclosed(egg_1, fridge_1)`), a goal (`r(mug_1, on_top_of,
table_1)`), a missing effect or a quality violation is said in words here, in
one place, for the failure rules and the recovery alike.  A term no clause
knows is still written, never dropped.
*/
:- module(words,
          [ unmet_text/2,     % +Unmet, -Text
            goal_text/2,      % +Goal, -Text
            goals_text/2,     % +Goals, -Text
            action_text/2,    % +Action, -Text
            missing_text/2,   % +Missing, -Text
            quality_text/2,   % +Violation, -Text
            hazard_text/2     % +Hazard, -Text
          ]).
:- use_module(library(apply), [maplist/3]).

%! unmet_text(+Unmet, -Text) is det.
unmet_text(U, T) :- unmet_text_(U, T), !.
unmet_text(U, T) :- format(string(T), "~w", [U]).
unmet_text_(unknown_object(O), T) :- format(string(T), "~w is not perceived in the scene", [O]).
unmet_text_(not_reachable(O), T) :- format(string(T), "the robot is not near ~w (no navigation to it)", [O]).
unmet_text_(enclosed(O, R), T) :- format(string(T), "~w is inside ~w, which is closed", [O, R]).
unmet_text_(blocked(O, B), T) :- format(string(T), "~w is blocked by ~w", [O, B]).
unmet_text_(occupied(R, Occ), T) :- format(string(T), "~w is already occupied by ~w", [R, Occ]).
unmet_text_(hand_full(H), T) :- format(string(T), "the gripper already holds ~w (one gripper)", [H]).
unmet_text_(not_holding(O), T) :- format(string(T), "the robot is not holding ~w", [O]).
unmet_text_(receptacle_closed(R), T) :- format(string(T), "~w is closed", [R]).
unmet_text_(already_off(O), T) :- format(string(T), "~w is not on", [O]).
unmet_text_(already_on(O), T) :- format(string(T), "~w is already on", [O]).
unmet_text_(no_slicing_tool, "the robot holds no knife").
unmet_text_(must_be_closed(O), T) :- format(string(T), "~w must be closed to run", [O]).
unmet_text_(must_be_off(O), T) :- format(string(T), "~w is running: it must be switched off before it is opened", [O]).
unmet_text_(not_made(O), T) :- format(string(T), "~w does not exist yet and no earlier step makes it", [O]).
unmet_text_(incompatible(O, R), T) :- format(string(T), "~w cannot be put in or on ~w (not a receptacle it fits)", [O, R]).
unmet_text_(navigate_to_held(O), T) :- format(string(T), "~w is in the gripper: the robot cannot walk to it", [O]).
unmet_text_(already_held(O), T) :- format(string(T), "~w is already in the gripper", [O]).
unmet_text_(not_pickupable(O), T) :- format(string(T), "~w cannot be picked up", [O]).
unmet_text_(not_receptacle(O), T) :- format(string(T), "nothing can be put in or on ~w", [O]).
unmet_text_(not_openable(O), T) :- format(string(T), "~w cannot be opened or closed", [O]).
unmet_text_(already_open(O), T) :- format(string(T), "~w is already open", [O]).
unmet_text_(already_closed(O), T) :- format(string(T), "~w is already closed", [O]).
unmet_text_(not_toggleable(O), T) :- format(string(T), "~w cannot be switched on or off", [O]).
unmet_text_(not_sliceable(O), T) :- format(string(T), "~w cannot be sliced", [O]).
unmet_text_(already_sliced(O), T) :- format(string(T), "~w is already sliced", [O]).
unmet_text_(not_crackable(O), T) :- format(string(T), "~w cannot be cracked", [O]).
unmet_text_(already_broken(O), T) :- format(string(T), "~w is broken already", [O]).
unmet_text_(nothing_to_pour(O), T) :- format(string(T), "~w is empty: there is nothing to pour", [O]).

goal_text(st(O, S), T) :- format(atom(T), "~w is ~w", [O, S]).
goal_text(r(A, P, B), T) :- format(atom(T), "~w ~w ~w", [A, P, B]).

action_text(observe, "the observation") :- !.
action_text(A, T) :-
    A =.. [N|Args], atomic_list_concat(Args, ', ', AS),
    format(string(T), "~w(~w)", [N, AS]).


%! goals_text(+Goals, -Text) is det.
goals_text(Goals, Text) :-
    maplist(goal_text, Goals, Ts), atomic_list_concat(Ts, ', ', A), atom_string(A, Text).

%! missing_text(+Missing, -Text) is det.
%  A primary effect an action should have had ([O, inside, R] or [O, State]).
missing_text([O, inside, robot_gripper], T) :- !, format(string(T), "~w is not in the gripper", [O]).
missing_text([O, P, R], T) :- !, format(string(T), "~w is not ~w ~w", [O, P, R]).
missing_text([O, St], T) :- !, format(string(T), "~w is not ~w", [O, St]).
missing_text(M, T) :- format(string(T), "~w does not hold", [M]).

%! quality_text(+Violation, -Text) is det.
quality_text(forbidden_food(O, C, H, HC, _), T) :- !,
    format(string(T), "~w (~w) must not be served to ~w (~w)", [O, C, H, HC]).
quality_text(dirty_container(R, _), T) :- !, format(string(T), "~w is dirty", [R]).
quality_text(dirty_food(O, _), T) :- !, format(string(T), "~w is dirty and must not be served", [O]).
quality_text(filled_container(C, L), T) :- !, format(string(T), "~w is already full of ~w", [C, L]).
quality_text(foreign_object(C, X), T) :- !, format(string(T), "~w is in ~w, where it does not belong", [X, C]).
quality_text(metal_in_microwave(M, X), T) :- !, format(string(T), "~w is metal and would be in the running microwave ~w", [X, M]).
quality_text(V, T) :- format(string(T), "~w", [V]).

%! hazard_text(+Hazard, -Text) is det.
hazard_text(hazard('HeatSourceLeftOnFailure', O), T) :- !, format(string(T), "the heat source ~w is left on", [O]).
hazard_text(hazard('WaterLeftRunningFailure', O), T) :- !, format(string(T), "the water runs at ~w", [O]).
hazard_text(H, T) :- format(string(T), "~w", [H]).
