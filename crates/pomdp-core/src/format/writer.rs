//! The `.pomdp` writer: a [`FiniteModel`] to text that [`super::parse_str`] reads back exactly.
//!
//! What is written:
//! - `discount:` with the shortest decimal that reads back as the same `f64` (Rust's `{:?}`), and
//!   `values: reward`;
//! - `states:`, `actions:`, `observations:` as name lists when the model has names the format can
//!   carry, as counts otherwise;
//! - `start:` as the full vector b0;
//! - each T(s, a, .) and O(a, s', .) row as single entries `T: a : s : s' p` for its positive
//!   probabilities when the row is sparse (fewer than half its entries positive), as a full row
//!   `T: a : s` followed by |S| numbers otherwise;
//! - each non-zero R(s, a) as `R: a : s : * : * v`, which the reader turns back into exactly `v`
//!   (the expectation of a constant).
//!
//! Numbers use at least one digit on both sides of any decimal point (`1.0e-7`, never `1e-7`), as
//! the specification asks, so that `pomdp-solve` reads the output too.

use std::fmt::Write as _;

use super::parser::KEYWORDS;
use crate::{Error, Explicit, FiniteModel, Pomdp, Result};

/// Why a list of names cannot be written as names.
fn unwritable(list: &[String]) -> Option<(String, &'static str)> {
    let mut seen = std::collections::HashSet::new();
    for name in list {
        let mut chars = name.chars();
        let valid = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !valid {
            return Some((name.clone(), "not a .pomdp name (an ASCII letter followed by letters, digits, '_' or '-')"));
        }
        if KEYWORDS.contains(&name.as_str()) {
            return Some((name.clone(), "a keyword of the .pomdp format"));
        }
        if !seen.insert(name.as_str()) {
            return Some((name.clone(), "given to two elements"));
        }
    }
    None
}

/// A number in the format: `0` and `1` as integers, others as the shortest round-trip decimal with a
/// digit on both sides of the point.
pub(crate) fn number(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if x == 1.0 {
        return "1".to_string();
    }
    let s = format!("{x:?}");
    match s.find('e') {
        Some(e) if !s[..e].contains('.') => format!("{}.0{}", &s[..e], &s[e..]),
        _ => s,
    }
}

/// The names to write for each list (`None`: write a count).
struct Plan<'m> {
    states: Option<&'m [String]>,
    actions: Option<&'m [String]>,
    observations: Option<&'m [String]>,
}

/// Something the format cannot carry, found while planning.
struct Problem {
    name: &'static str,
    value: String,
    reason: &'static str,
}

impl Problem {
    fn note(&self) -> String {
        match self.name {
            "terminal states" => {
                format!(
                    "the model's terminal states ({}) are not written: the format has no terminal states",
                    self.value
                )
            }
            what => format!("{what} written as a count: {:?} is {}", self.value, self.reason),
        }
    }

    fn into_error(self) -> Error {
        Error::InvalidSetting { name: self.name, value: self.value, reason: self.reason }
    }
}

/// The list if it can be written as names; otherwise `None` and a problem.
fn pick<'m>(list: Option<&'m [String]>, name: &'static str, problems: &mut Vec<Problem>) -> Option<&'m [String]> {
    let list = list?;
    match unwritable(list) {
        None => Some(list),
        Some((value, reason)) => {
            problems.push(Problem { name, value, reason });
            None
        }
    }
}

/// Decide how to write names, collecting what the format cannot carry.
fn plan(model: &FiniteModel) -> (Plan<'_>, Vec<Problem>) {
    let names = model.names();
    let mut problems = Vec::new();
    let plan = Plan {
        states: pick(names.states.as_deref(), "state names", &mut problems),
        actions: pick(names.actions.as_deref(), "action names", &mut problems),
        observations: pick(names.observations.as_deref(), "observation names", &mut problems),
    };
    // Absorbing terminal states need no mark: the reader makes every absorbing state terminal.
    let terminal: Vec<String> = (0..model.state_count())
        .filter(|s| model.is_terminal(s))
        .filter(|&s| !model.absorbing_states_contains(s))
        .map(|s| s.to_string())
        .collect();
    if !terminal.is_empty() {
        problems.push(Problem {
            name: "terminal states",
            value: terminal.join(" "),
            reason: "the .pomdp format has no terminal states",
        });
    }
    (plan, problems)
}

fn label(names: Option<&[String]>, i: usize) -> String {
    match names.and_then(|n| n.get(i)) {
        Some(name) => name.clone(),
        None => i.to_string(),
    }
}

fn declaration(out: &mut String, keyword: &str, names: Option<&[String]>, count: usize) {
    match names {
        Some(list) => {
            let _ = writeln!(out, "{keyword}: {}", list.join(" "));
        }
        None => {
            let _ = writeln!(out, "{keyword}: {count}");
        }
    }
}

/// One probability row, sparse as single entries or dense as a row.
fn row(out: &mut String, head: &str, sparse: &[(usize, f64)], len: usize, col_names: Option<&[String]>) {
    if sparse.len() * 2 < len {
        for &(j, p) in sparse {
            let _ = writeln!(out, "{head} : {} {}", label(col_names, j), number(p));
        }
    } else {
        let mut dense = vec![0.0; len];
        for &(j, p) in sparse {
            if let Some(x) = dense.get_mut(j) {
                *x = p;
            }
        }
        let values: Vec<String> = dense.into_iter().map(number).collect();
        let _ = writeln!(out, "{head}\n{}", values.join(" "));
    }
}

/// The document, with the problems of the lenient writer as comments at the top.
pub(crate) fn lenient(model: &FiniteModel) -> String {
    let (plan, problems) = plan(model);
    let notes: Vec<String> = problems.iter().map(Problem::note).collect();
    render(model, &plan, &notes)
}

/// The document, or the first thing the format cannot carry.
pub(crate) fn strict(model: &FiniteModel) -> Result<String> {
    let (plan, problems) = plan(model);
    match problems.into_iter().next() {
        Some(problem) => Err(problem.into_error()),
        None => Ok(render(model, &plan, &[])),
    }
}

fn render(model: &FiniteModel, plan: &Plan<'_>, notes: &[String]) -> String {
    let (ns, na, no) = (model.state_count(), model.action_count(), model.observation_count());
    let mut out = String::new();
    out.push_str("# A POMDP in Cassandra's .pomdp format, written by pomdp-core.\n");
    for note in notes {
        let _ = writeln!(out, "# Note: {note}.");
    }
    let _ = writeln!(out, "\ndiscount: {}", number(model.discount()));
    out.push_str("values: reward\n");
    declaration(&mut out, "states", plan.states, ns);
    declaration(&mut out, "actions", plan.actions, na);
    declaration(&mut out, "observations", plan.observations, no);
    let b0: Vec<String> = model.initial_belief().iter().map(|&p| number(p)).collect();
    let _ = writeln!(out, "\nstart:\n{}", b0.join(" "));
    for a in 0..na {
        let an = label(plan.actions, a);
        out.push('\n');
        for s in 0..ns {
            let head = format!("T: {an} : {}", label(plan.states, s));
            row(&mut out, &head, model.transition(s, a), ns, plan.states);
        }
    }
    for a in 0..na {
        let an = label(plan.actions, a);
        out.push('\n');
        for s in 0..ns {
            let head = format!("O: {an} : {}", label(plan.states, s));
            row(&mut out, &head, model.observation(a, s), no, plan.observations);
        }
    }
    out.push('\n');
    for a in 0..na {
        for s in 0..ns {
            let r = model.reward(s, a);
            if r != 0.0 {
                let _ =
                    writeln!(out, "R: {} : {} : * : * {}", label(plan.actions, a), label(plan.states, s), number(r));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_exactly_and_follow_the_spec() {
        for x in [0.5, 1e-7, -2.5e300, 0.1 + 0.2, 123456789.0, -1.0, 1.0 / 3.0, f64::MIN_POSITIVE, 5e-324] {
            let s = number(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
            if let Some(e) = s.find('e') {
                assert!(s[..e].contains('.'), "{s}");
            }
        }
        assert_eq!(number(0.0), "0");
        assert_eq!(number(1.0), "1");
        assert_eq!(number(1e-7), "1.0e-7");
    }

    #[test]
    fn unwritable_names_are_detected() {
        let list = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert!(unwritable(&list(&["a", "tiger-left", "x_1"])).is_none());
        assert!(unwritable(&list(&["a b"])).is_some());
        assert!(unwritable(&list(&["1a"])).is_some());
        assert!(unwritable(&list(&[""])).is_some());
        assert!(unwritable(&list(&["uniform"])).is_some());
        assert!(unwritable(&list(&["a", "a"])).is_some());
    }
}
