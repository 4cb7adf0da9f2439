//! Unit tests of the reader and writer: each syntactic form, each error with its place.

use super::*;
use crate::{Explicit, Pomdp};

const HEAD: &str = "discount: 0.9\nvalues: reward\nstates: s0 s1 s2\nactions: a b\nobservations: x y\n";

/// A complete body after `HEAD` except what `extra` adds or overrides.
fn with(extra: &str) -> String {
    format!("{HEAD}T: * uniform\nO: * uniform\n{extra}")
}

fn ok(text: &str) -> FiniteModel {
    match parse_str(text) {
        Ok(m) => m,
        Err(e) => panic!("{e}\n--- input ---\n{text}"),
    }
}

/// The error's line, column and message.
fn err(text: &str) -> (usize, usize, String) {
    match parse_str(text) {
        Err(Error::Parse { line, column, message, file: None }) => (line, column, message),
        Err(other) => panic!("expected a parse error, got {other:?}"),
        Ok(_) => panic!("expected an error for\n{text}"),
    }
}

#[track_caller]
fn assert_err(text: &str, line: usize, column: usize, needle: &str) {
    let (l, c, m) = err(text);
    assert_eq!((l, c), (line, column), "{m}");
    assert!(m.contains(needle), "message {m:?} lacks {needle:?}");
}

// ----- forms -----

#[test]
fn preamble_with_names_and_counts() {
    let m = ok(&with(""));
    assert_eq!((m.state_count(), m.action_count(), m.observation_count()), (3, 2, 2));
    assert_eq!(m.discount(), 0.9);
    assert_eq!(m.names().states.as_deref(), Some(&["s0".to_string(), "s1".into(), "s2".into()][..]));
    let m = ok("states: 4 discount: 1.0 observations: 3 values: reward actions: 2 T: * identity O: * uniform");
    assert_eq!((m.state_count(), m.action_count(), m.observation_count()), (4, 2, 3));
    assert_eq!(m.names(), &crate::Names::default());
}

#[test]
fn transition_forms() {
    // Matrix, identity, row, uniform row, single entries, wildcards, and reset.
    let m = ok(&format!(
        "{HEAD}start: 0.2 0.3 0.5\n\
         T: a\n1 0 0\n0 1 0\n0 0\n1\n\
         T: b identity\n\
         T: b : s0\n0.25 0.25 0.5\n\
         T: b : s1 uniform\n\
         T: b : 2 reset\n\
         O: * uniform"
    ));
    assert_eq!(m.transition_dense(2, 0), vec![0.0, 0.0, 1.0]);
    assert_eq!(m.transition_dense(0, 1), vec![0.25, 0.25, 0.5]);
    let third = m.transition_dense(1, 1);
    assert!(third.iter().all(|&p| (p - 1.0 / 3.0).abs() < 1e-15), "{third:?}");
    assert_eq!(m.transition_dense(2, 1), vec![0.2, 0.3, 0.5]);
    let m = ok(&format!("{HEAD}T: * : * : s1 1.0\nO: * uniform"));
    for s in 0..3 {
        for a in 0..2 {
            assert_eq!(m.transition(s, a), &[(1, 1.0)]);
        }
    }
    // Single entries over a wildcard row, and a wildcard start state with a named end.
    let m = ok(&format!("{HEAD}T: * : * : * 0.0\nT: a : * : s0 0.5\nT: a : * : 2 0.5\nT: b identity\nO: * uniform"));
    assert_eq!(m.transition_dense(1, 0), vec![0.5, 0.0, 0.5]);
}

#[test]
fn observation_forms() {
    let m = ok(&format!(
        "{HEAD}T: * identity\n\
         O: a\n0.85 0.15\n0.15 0.85\n0.5 0.5\n\
         O: b : s0 1 0\n\
         O: b : s1 uniform\n\
         O: b : s2 : y 1.0\n\
         O: b : s2 : x 0"
    ));
    assert_eq!(m.observation_dense(0, 0), vec![0.85, 0.15]);
    assert_eq!(m.observation_dense(0, 1), vec![0.15, 0.85]);
    assert_eq!(m.observation_dense(1, 0), vec![1.0, 0.0]);
    assert_eq!(m.observation_dense(1, 1), vec![0.5, 0.5]);
    assert_eq!(m.observation_dense(1, 2), vec![0.0, 1.0]);
}

#[test]
fn reward_forms_and_expectation() {
    // T(s0, a) = (0.5, 0.5, 0); O(a, s') uniform over x, y.
    let body = |r: &str| format!("{HEAD}T: * identity\nT: a : s0\n0.5 0.5 0\nO: * uniform\n{r}");
    // Single entry: only s' = s1, o = y pays 8: R(s0, a) = 0.5 * 0.5 * 8 = 2.
    assert_eq!(ok(&body("R: a : s0 : s1 : y 8")).reward(0, 0), 2.0);
    // Row over observations: R(a, s0, s0, .) = (4, 0): 0.5 * 0.5 * 4 = 1.
    assert_eq!(ok(&body("R: a : s0 : s0 4 0")).reward(0, 0), 1.0);
    // Matrix |S| x |O| for (a, s0): rows s' = s0, s1, s2.
    let m = ok(&body("R: a : s0\n2 2\n6 6\n100 100"));
    assert_eq!(m.reward(0, 0), 0.5 * 2.0 + 0.5 * 6.0);
    // Wildcards and constants are exact; other pairs stay 0.
    let m = ok(&body("R: * : * : * : * -0.04\nR: b : s2 : * : * 1e3"));
    assert_eq!(m.reward(0, 0), -0.04);
    assert_eq!(m.reward(1, 1), -0.04);
    assert_eq!(m.reward(2, 1), 1000.0);
    assert_eq!(ok(&body("")).reward(1, 0), 0.0);
    // Cheese-style: a reward for reaching a state, from every state.
    let m = ok(&body("R: * : * : s1 : * 1.0"));
    assert_eq!(m.reward(0, 0), 0.5);
    assert_eq!(m.reward(1, 1), 1.0);
    assert_eq!(m.reward(2, 1), 0.0);
}

#[test]
fn later_entries_overwrite_earlier_ones() {
    let m = ok(&format!(
        "{HEAD}T: * uniform\nT: a : s0 : s0 1\nT: a : s0 : s1 0\nT: a : s0 : s2 0\nO: * uniform\n\
         R: * : * : * : * 5\nR: a : s0 : * : * 7\nR: a : s0 : s1 : x 1\nR: a : s0 : * : * 3"
    ));
    assert_eq!(m.transition(0, 0), &[(0, 1.0)]);
    assert_eq!(m.reward(0, 0), 3.0);
    assert_eq!(m.reward(1, 0), 5.0);
    // A full row after single entries replaces them all.
    let m = ok(&format!("{HEAD}T: a : s0 : s0 0.7\nT: * uniform\nO: * uniform"));
    assert!((m.transition_dense(0, 0)[0] - 1.0 / 3.0).abs() < 1e-15);
}

#[test]
fn start_forms() {
    assert_eq!(ok(&with("")).initial_belief().len(), 3);
    let uniform = ok(&with("")).initial_belief().to_vec();
    assert!(uniform.iter().all(|&p| (p - 1.0 / 3.0).abs() < 1e-15));
    let text = |start: &str| format!("{HEAD}{start}\nT: * uniform\nO: * uniform");
    assert_eq!(ok(&text("start: uniform")).initial_belief(), &uniform[..]);
    assert_eq!(ok(&text("start:\n0.5 0 0.5")).initial_belief(), &[0.5, 0.0, 0.5]);
    assert_eq!(ok(&text("start: s1")).initial_belief(), &[0.0, 1.0, 0.0]);
    assert_eq!(ok(&text("start: 2")).initial_belief(), &[0.0, 0.0, 1.0]);
    assert_eq!(ok(&text("start include: s0 2")).initial_belief(), &[0.5, 0.0, 0.5]);
    assert_eq!(ok(&text("start exclude: s0 s2")).initial_belief(), &[0.0, 1.0, 0.0]);
    assert_eq!(ok(&text("start exclude: 1")).initial_belief(), &[0.5, 0.0, 0.5]);
    // With one state, a single number is the probability vector.
    let m = ok("discount: 0.5 values: reward states: 1 actions: 1 observations: 1 start: 1 T: * identity O: * uniform");
    assert_eq!(m.initial_belief(), &[1.0]);
}

#[test]
fn cost_values_are_negated() {
    let m = ok(&with("R: * : * : * : * 2.5").replace("values: reward", "values: cost"));
    assert_eq!(m.reward(0, 0), -2.5);
}

#[test]
fn comments_whitespace_and_wrapping() {
    let text = "# leading comment\n\
        discount:0.9 # trailing\n values :reward\r\n\tstates: s0 s1 s2 # names\n\
        actions:\na\nb observations: x y\n\
        T:a\n1 0 0 0 1 0 # wrapped anyhow\n 0 0 1\n\
        T:b:*\n0 0\n1\nO:*\n0.5 0.5 0.5\n0.5 0.5 0.5 # end";
    let m = ok(text);
    assert_eq!(m.transition(1, 0), &[(1, 1.0)]);
    assert_eq!(m.transition(0, 1), &[(2, 1.0)]);
}

#[test]
fn numbers_in_every_spelling() {
    let m = ok(&format!(
        "{HEAD}T: * uniform\nO: a : * 2.5e-1 .75\nO: b : * 1. 0\nR: a : * : * : * +1E2\nR: b : * : * : * -3"
    ));
    assert_eq!(m.observation_dense(0, 0), vec![0.25, 0.75]);
    assert_eq!(m.observation_dense(1, 2), vec![1.0, 0.0]);
    assert_eq!(m.reward(0, 0), 100.0);
    assert_eq!(m.reward(0, 1), -3.0);
}

#[test]
fn near_normalised_rows_are_accepted_and_made_exact() {
    let m = ok(&format!("{HEAD}T: * uniform\nT: a : s0 0.3333333 0.3333333 0.3333333\nO: * uniform"));
    let row = m.transition_dense(0, 0);
    assert_eq!(row.iter().sum::<f64>(), 1.0);
}

// ----- errors -----

#[test]
fn rows_that_do_not_sum_to_one() {
    let (l, c, m) = err(&with("T: a : s1\n0.5 0.4 0"));
    // The row error names the entry that last wrote the row: line 8, column 1.
    assert_eq!((l, c), (8, 1), "{m}");
    assert!(m.contains("T(a=a, s=s1, .) sums to 0.9"), "{m}");
    let (l, c, m) = err(&format!("{HEAD}T: * identity\nO: * uniform\n  O: b : s2 : x 0.3"));
    assert_eq!((l, c), (8, 3), "{m}");
    assert!(m.contains("O(a=b, s'=s2, .) sums to 0.8"), "{m}");
    // The start vector is checked where it is given.
    assert_err(&format!("{HEAD}start: 0.5 0.5 0.5\nT: * uniform O: * uniform"), 6, 1, "start distribution sums to 1.5");
}

#[test]
fn rows_never_given() {
    let (l, c, m) = err(&format!("{HEAD}T: a uniform\nO: * uniform"));
    assert_eq!((l, c), (0, 0));
    assert!(m.contains("T(a=b, s=s0, .) is never given"), "{m}");
    let (_, _, m) = err(&format!("{HEAD}T: * uniform\nO: * : s0 uniform"));
    assert!(m.contains("O(a=a, s'=s1, .) is never given"), "{m}");
}

#[test]
fn unknown_names_and_indices() {
    assert_err(&with("T: c : s0 : s0 1"), 8, 4, "unknown action `c`");
    assert_err(&with("T: a : s0 : s9 1"), 8, 13, "unknown state `s9`");
    assert_err(&with("O: a : s0 : z 1"), 8, 13, "unknown observation `z`");
    assert_err(&with("T: a : 3 : 0 1"), 8, 8, "state index 3 is out of range");
    assert_err(&with("R: 2 : * : * : * 1"), 8, 4, "action index 2 is out of range");
    assert_err(&format!("{HEAD}start: s7"), 6, 8, "unknown state `s7`");
    assert_err(&format!("{HEAD}start include: s0 q"), 6, 19, "unknown state `q`");
    let counted = "discount: 0.9 values: reward states: 2 actions: 1 observations: 1\nT: 0 : left uniform";
    assert_err(counted, 2, 8, "only counted");
}

#[test]
fn wrong_counts_of_numbers() {
    // Too few: the next entry's keyword where a number is due.
    assert_err(&with("T: a : s0 0.5 0.5\nR: * : * : * : * 1"), 9, 1, "too few numbers: a T row needs 3, found 2");
    // Too many: the extra number.
    assert_err(&with("T: a : s0 0.5 0.5 0 0"), 8, 21, "too many numbers: a T row takes 3");
    assert_err(&with("O: a\n1 0 1 0 1 0 1"), 9, 13, "too many numbers: an O matrix");
    assert_err(&with("R: a : s0 : s1 : x 1 2"), 8, 22, "too many numbers: a single R entry takes 1");
    assert_err(&with("R: a : s0 : s1 1 2 3"), 8, 20, "too many numbers: an R row");
    assert_err(&format!("{HEAD}start: 0.5 0.5\nT: * uniform"), 7, 1, "too few numbers: the start distribution needs 3");
}

#[test]
fn truncated_input() {
    let full = with("R: a : s0 : s1 : x 1");
    // Cut in the middle of the last entry: every cut gives an end-of-input error at the end.
    for cut in ["R: a : s0 : s1 : x", "R: a : s0 : s1 :", "R: a : s0 :", "R: a", "R:"] {
        let text = &full[..full.find("R: a").unwrap() + cut.len()];
        let (l, c, m) = err(text);
        assert_eq!((l, c), (8, cut.len() + 1), "{cut}: {m}");
        assert!(m.contains("unexpected end of input"), "{cut}: {m}");
    }
    assert_err(
        "discount: 0.9 values: reward states: 3 actions: 1 observations: 1 T: 0\n0.5",
        2,
        4,
        "unexpected end of input",
    );
    assert_err("discount:", 1, 10, "unexpected end of input: expected the discount factor");
    assert_err(&with("T"), 8, 2, "unexpected end of input: expected `:` after `T`");
    assert_err(&with("R: a :"), 8, 7, "unexpected end of input: expected a state");
    assert_err(&with("O: a : s0 0.5"), 8, 14, "unexpected end of input: expected 2 numbers for an O row, found 1");
}

#[test]
fn non_numbers_where_numbers_are_due() {
    assert_err(&with("T: a : s0 0.5 half 0.5"), 8, 15, "too few numbers");
    assert_err(
        &with("R: a : s0 : s1 : x many"),
        8,
        20,
        "too few numbers: a single R entry needs 1, found 0 before `many`",
    );
    assert_err("discount: high", 1, 11, "expected the discount factor");
    assert_err("states: 2.5", 1, 9, "expected a count or a list of state names");
}

#[test]
fn bad_values() {
    assert_err(&with("T: a : s0 : s0 1.5"), 8, 16, "probability 1.5 is above 1");
    assert_err(&with("O: a : s0 : x -0.5"), 8, 15, "probability -0.5 is negative");
    assert_err("discount: 1.5", 1, 11, "discount 1.5 is outside (0, 1]");
    assert_err("discount: 0", 1, 11, "outside (0, 1]");
    assert_err("values: profit", 1, 9, "expected `reward` or `cost`");
    assert_err(&with("R: a : s0 : s1 : x 1e400"), 8, 20, "out of range");
    assert_err("states: a\nb$", 2, 1, "invalid character '$'");
    assert_err("states: a ; b", 1, 11, "unexpected character ';'");
}

#[test]
fn preamble_errors() {
    let no_discount = HEAD.replace("discount: 0.9\n", "");
    assert_err(&format!("{no_discount}T: * uniform"), 5, 1, "no `discount:`");
    let no_values = HEAD.replace("values: reward\n", "");
    assert_err(&format!("{no_values}T: * uniform"), 5, 1, "no `values:`");
    let no_obs = HEAD.replace("observations: x y\n", "");
    assert_err(&format!("{no_obs}T: * uniform"), 5, 1, "no `observations:`");
    assert_err("", 1, 1, "no `discount:`");
    assert_err("# only a comment\n", 2, 1, "no `discount:`");
    assert_err(&format!("{HEAD}states: 3"), 6, 1, "`states:` is given twice (first at line 3, column 1)");
    assert_err(&format!("{HEAD}discount: 0.5"), 6, 1, "`discount:` is given twice");
    assert_err(&with("discount: 0.5"), 8, 1, "must come before every T, O and R entry");
    assert_err("discount: 0.9 start: uniform", 1, 15, "`states:` must come before `start`");
    assert_err("states: a b a", 1, 13, "state name `a` is given twice");
    assert_err("states: a uniform b", 1, 11, "`uniform` is a keyword");
    assert_err("states: 0", 1, 9, "at least one state");
    assert_err("actions: 99999999999999999999", 1, 10, "exceeds the limit");
    assert_err(&format!("states: {}", MAX_COUNT + 1), 1, 9, "exceeds the limit");
    assert_err(
        "discount: 0.9 values: reward states: 1000000 actions: 100 observations: 2 T: * uniform",
        1,
        30,
        "ReadLimits::max_nonzeros",
    );
    // 20 000 uniform rows of 20 000 entries: refused before any is materialised, at the entry.
    assert_err(
        "discount: 0.9 values: reward states: 20000 actions: 1 observations: 2 T: * uniform O: * uniform",
        1,
        71,
        "more than the limit of 134217728 (ReadLimits::max_nonzeros",
    );
    assert_err(&format!("{HEAD}start exclude: s0 s1 s2\nT: * uniform"), 6, 1, "excludes every state");
    assert_err(&with("R: a uniform"), 8, 6, "expected `:` after the action of an R entry");
    assert_err(&with("T: a : s0 identity"), 8, 11, "`identity` applies to a whole matrix");
    assert_err(&with("O: a identity"), 8, 6, "`identity` applies only to T");
    assert_err(&with("O: a : s0 reset"), 8, 11, "`reset` applies only to T rows");
    assert_err(&with("X: a"), 8, 1, "unexpected `X`");
}

#[test]
fn invalid_utf8_has_a_place() {
    let e = parse_bytes(b"discount: 0.9\n# caf\xc3\xa9 ok\nstates: a \xc3(").unwrap_err();
    assert!(matches!(e, Error::Parse { line: 3, column: 11, .. }), "{e}");
    let m = parse_bytes(with("# caf\u{e9}\n").as_bytes()).unwrap();
    assert_eq!(m.state_count(), 3);
}

// ----- writing -----

#[test]
fn writer_output_reads_back_and_is_a_fixed_point() {
    let m = ok(&format!(
        "{HEAD}start: 0.1 0.2 0.7\nT: * uniform\nT: a : s0 0.1 0.2 0.7\nO: a uniform\nO: b : * 0.3 0.7\n\
         R: a : s0 : s1 : y 3\nR: * : s2 : * : * -1"
    ));
    let text = to_string(&m);
    let back = ok(&text);
    assert_eq!(m.max_difference(&back), Some(0.0), "{text}");
    assert_eq!(back.names(), m.names());
    assert_eq!(to_string(&back), text);
    assert!(text.contains("values: reward"));
    assert!(text.contains("states: s0 s1 s2"));
    assert!(text.contains("R: b : s2 : * : * -1.0"), "{text}");
}

#[test]
fn lenient_writer_notes_what_it_cannot_carry() {
    let m = ok(&with(""))
        .with_names(crate::Names { states: Some(vec!["s 0".into(), "T".into(), "x".into()]), ..Default::default() });
    let m = m.unwrap().with_terminal_states(&[2]).unwrap();
    let text = to_string(&m);
    assert!(text.contains("states: 3"), "{text}");
    assert!(text.contains("# Note: state names written as a count"), "{text}");
    assert!(text.contains("terminal states (2)"), "{text}");
    let back = ok(&text);
    assert_eq!(back.max_difference(&m), Some(0.0));
    assert!(back.names().states.is_none());
    assert!(matches!(try_to_string(&m), Err(Error::InvalidSetting { name: "state names", .. })));
}

#[test]
fn write_file_refuses_to_overwrite_unless_told() {
    let dir = std::env::temp_dir().join(format!("pomdp-core-format-unit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("m.pomdp");
    let _ = std::fs::remove_file(&path);
    std::fs::write(&path, "precious").unwrap();
    let m = ok(&with(""));
    let e = write_file(&path, &m, WriteMode::CreateNew).unwrap_err();
    assert!(matches!(&e, Error::Io { path: p, .. } if p == &path), "{e}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "precious");
    write_file(&path, &m, WriteMode::Overwrite).unwrap();
    assert_eq!(read_file(&path).unwrap().max_difference(&m), Some(0.0));
    // No temporary file is left behind.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    std::fs::write(&path, "discount: 2").unwrap();
    let e = read_file(&path).unwrap_err();
    assert!(matches!(&e, Error::Parse { file: Some(p), line: 1, column: 11, .. } if p == &path), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
