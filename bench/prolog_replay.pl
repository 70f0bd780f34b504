/*  Replay a recording of bench/prolog_record.py into a bare swipl:

        swipl bench/prolog_replay.pl RECORD.jsonl MODE [REPO]

    REPO (default: this checkout) is the checkout whose prolog/load.pl is
    loaded.  MODE:
      check    every answer must equal the recorded one (prints mismatches);
      time     CPU time per request, by operation;
      infer    inferences per request, by operation (deterministic: compares
               two versions whatever the machine's load);
      profile  profile/1 of the whole replay, the flat table;
      callers  the same with cumulative times.
*/
:- use_module(library(http/json)).
:- use_module(library(readutil)).
:- use_module(library(statistics)).
:- initialization(main, main).
:- discontiguous run/2.

main :-
    current_prolog_flag(argv, [File, Mode|Rest]),
    (   Rest = [Repo|_] -> true
    ;   prolog_load_context(directory, _) -> true
    ;   true
    ),
    (   var(Repo)
    ->  source_file(main, This), file_directory_name(This, Bench),
        file_directory_name(Bench, Repo)
    ;   true
    ),
    atom_concat(Repo, '/prolog/load.pl', Load),
    load_files(user:Load, []),
    read_pairs(File, Pairs),
    length(Pairs, N), format(user_error, "~w requests~n", [N]),
    run(Mode, Pairs).

read_pairs(File, Pairs) :-
    read_file_to_string(File, S, []),
    split_string(S, "\n", "", Lines0), exclude(==(""), Lines0, Lines),
    maplist([L, Req-Ans]>>(setup_call_cleanup(open_string(L, St), json_read_dict(St, [Req, Ans], [value_string_as(string)]), close(St))), Lines, Pairs).

op_of(Req, Op) :- atom_json_dict(Req, D, []), ( get_dict(op, D, Op) -> true ; Op = "?" ).

run(check, Pairs) :-
    foldl([Req-Ans, M0-K0, M-K]>>( recover:api_call(Req, 30, Out),
                                ( Out == Ans -> M = M0 ; M is M0 + 1,
                                  ( M0 < 5 -> format("MISMATCH ~w~n  want ~w~n  got  ~w~n", [K0, Ans, Out]) ; true ) ),
                                K is K0 + 1 ), Pairs, 0-0, Mis-_),
    format("mismatches: ~w~n", [Mis]).
run(time, Pairs) :-
    garbage_collect,
    get_time(W0), statistics(cputime, T0),
    findall(Op-D, ( member(Req-_, Pairs), op_of(Req, Op), statistics(cputime, S0),
                    recover:api_call(Req, 30, _), statistics(cputime, S1), D is S1 - S0 ), ODs),
    statistics(cputime, T1), get_time(W1), T is T1 - T0, W is W1 - W0,
    format("total cpu ~3f s, wall ~3f s~n", [T, W]),
    keysort(ODs, Sorted), group_pairs_by_key(Sorted, G),
    forall(member(Op-Ds, G), ( length(Ds, C), sum_list(Ds, Sum), msort(Ds, Ss), nth1_med(Ss, Med),
                               format("  ~w: n=~w total ~3f s mean ~3f ms median ~3f ms~n",
                                      [Op, C, Sum, Sum/C*1000, Med*1000]) )).
nth1_med(L, M) :- length(L, N), K is max(1, (N+1)//2), nth1(K, L, M).
run(profile, Pairs) :-
    profile(forall(member(Req-_, Pairs), recover:api_call(Req, 30, _))),
    show_profile([top(60), cumulative(false)]).
run(callers, Pairs) :-
    profile(forall(member(Req-_, Pairs), recover:api_call(Req, 30, _))),
    show_profile([top(40), cumulative(true)]).
run(infer, Pairs) :-
    findall(Op-D, ( member(Req-_, Pairs), op_of(Req, Op), statistics(inferences, I0),
                    recover:api_call(Req, 30, _), statistics(inferences, I1), D is I1 - I0 ), ODs),
    keysort(ODs, Sorted), group_pairs_by_key(Sorted, G),
    forall(member(Op-Ds, G), ( length(Ds, C), sum_list(Ds, Sum), M is Sum / C,
                               format("  ~w: n=~w inferences/request ~0f~n", [Op, C, M]) )).
