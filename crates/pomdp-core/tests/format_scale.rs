//! The `.pomdp` reader at scale: wildcard entries against a dense reference interpreter, files of many
//! wildcard lines, sparse models of tens of thousands of states, the read limits, and absorbing states.

use std::path::PathBuf;

use pomdp_core::format::{self, ReadLimits};
use pomdp_core::{Error, Explicit, FiniteModel, Pomdp};
use proptest::prelude::*;

// ----- a dense reference for wildcard-heavy documents -----

/// One entry of the subset the reference interprets; `None` stands for `*`.
#[derive(Debug, Clone)]
enum Entry {
    TMatrixUniform(Option<usize>),
    TIdentity(Option<usize>),
    TRowUniform(Option<usize>, Option<usize>),
    TRowReset(Option<usize>, Option<usize>),
    TRow(Option<usize>, Option<usize>, Vec<f64>),
    TOne(Option<usize>, Option<usize>, Option<usize>, f64),
    OMatrixUniform(Option<usize>),
    ORowUniform(Option<usize>, Option<usize>),
    OOne(Option<usize>, Option<usize>, Option<usize>, f64),
    ROne(Option<usize>, Option<usize>, Option<usize>, Option<usize>, f64),
    RRow(Option<usize>, Option<usize>, Option<usize>, Vec<f64>),
}

fn sel(x: Option<usize>) -> String {
    x.map_or("*".to_string(), |i| i.to_string())
}

fn nums(v: &[f64]) -> String {
    v.iter().map(f64::to_string).collect::<Vec<_>>().join(" ")
}

impl Entry {
    fn text(&self) -> String {
        use Entry::*;
        match self {
            TMatrixUniform(a) => format!("T: {} uniform", sel(*a)),
            TIdentity(a) => format!("T: {} identity", sel(*a)),
            TRowUniform(a, s) => format!("T: {} : {} uniform", sel(*a), sel(*s)),
            TRowReset(a, s) => format!("T: {} : {} reset", sel(*a), sel(*s)),
            TRow(a, s, v) => format!("T: {} : {} {}", sel(*a), sel(*s), nums(v)),
            TOne(a, s, n, p) => format!("T: {} : {} : {} {p}", sel(*a), sel(*s), sel(*n)),
            OMatrixUniform(a) => format!("O: {} uniform", sel(*a)),
            ORowUniform(a, s) => format!("O: {} : {} uniform", sel(*a), sel(*s)),
            OOne(a, s, o, p) => format!("O: {} : {} : {} {p}", sel(*a), sel(*s), sel(*o)),
            ROne(a, s, n, o, v) => format!("R: {} : {} : {} : {} {v}", sel(*a), sel(*s), sel(*n), sel(*o)),
            RRow(a, s, n, v) => format!("R: {} : {} : {} {}", sel(*a), sel(*s), sel(*n), nums(v)),
        }
    }
}

fn range(x: Option<usize>, n: usize) -> std::ops::Range<usize> {
    x.map_or(0..n, |i| i..i + 1)
}

/// The tables as the format's semantics define them: entries in file order, later ones overwriting.
struct Reference {
    /// `t[a][s]`, `None` until written.
    t: Vec<Vec<Option<Vec<f64>>>>,
    o: Vec<Vec<Option<Vec<f64>>>>,
    /// `r[a][s][s'][o]`.
    r: Vec<Vec<Vec<Vec<f64>>>>,
}

impl Reference {
    fn run(ns: usize, na: usize, no: usize, entries: &[Entry]) -> Self {
        let mut m = Reference {
            t: vec![vec![None; ns]; na],
            o: vec![vec![None; ns]; na],
            r: vec![vec![vec![vec![0.0; no]; ns]; ns]; na],
        };
        let b0 = vec![1.0 / ns as f64; ns];
        for e in entries {
            use Entry::*;
            match e {
                TMatrixUniform(a) => m.t_set(*a, None, ns, |_, row| row.fill(1.0 / ns as f64)),
                TIdentity(a) => m.t_set(*a, None, ns, |s, row| {
                    row.fill(0.0);
                    row[s] = 1.0;
                }),
                TRowUniform(a, s) => m.t_set(*a, *s, ns, |_, row| row.fill(1.0 / ns as f64)),
                TRowReset(a, s) => m.t_set(*a, *s, ns, |_, row| row.copy_from_slice(&b0)),
                TRow(a, s, v) => m.t_set(*a, *s, ns, |_, row| row.copy_from_slice(v)),
                TOne(a, s, n, p) => m.t_set(*a, *s, ns, |_, row| range(*n, ns).for_each(|j| row[j] = *p)),
                OMatrixUniform(a) => m.o_set(*a, None, ns, no, |row| row.fill(1.0 / no as f64)),
                ORowUniform(a, s) => m.o_set(*a, *s, ns, no, |row| row.fill(1.0 / no as f64)),
                OOne(a, s, o, p) => m.o_set(*a, *s, ns, no, |row| range(*o, no).for_each(|j| row[j] = *p)),
                ROne(a, s, n, o, v) => {
                    for ai in range(*a, na) {
                        for si in range(*s, ns) {
                            for ni in range(*n, ns) {
                                for oi in range(*o, no) {
                                    m.r[ai][si][ni][oi] = *v;
                                }
                            }
                        }
                    }
                }
                RRow(a, s, n, v) => {
                    for ai in range(*a, na) {
                        for si in range(*s, ns) {
                            for ni in range(*n, ns) {
                                m.r[ai][si][ni].copy_from_slice(v);
                            }
                        }
                    }
                }
            }
        }
        m
    }

    fn t_set(&mut self, a: Option<usize>, s: Option<usize>, ns: usize, f: impl Fn(usize, &mut Vec<f64>)) {
        let na = self.t.len();
        for ai in range(a, na) {
            for si in range(s, ns) {
                let row = self.t[ai][si].get_or_insert_with(|| vec![0.0; ns]);
                f(si, row);
            }
        }
    }

    fn o_set(&mut self, a: Option<usize>, s: Option<usize>, ns: usize, no: usize, f: impl Fn(&mut Vec<f64>)) {
        let na = self.o.len();
        for ai in range(a, na) {
            for si in range(s, ns) {
                f(self.o[ai][si].get_or_insert_with(|| vec![0.0; no]));
            }
        }
    }

    /// Whether every row is given and sums to one.
    fn valid(&self) -> bool {
        let ok = |row: &Option<Vec<f64>>| row.as_ref().is_some_and(|r| (r.iter().sum::<f64>() - 1.0).abs() <= 1e-6);
        self.t.iter().flatten().all(ok) && self.o.iter().flatten().all(ok)
    }
}

fn arb_case() -> impl Strategy<Value = (usize, usize, usize, Vec<Entry>)> {
    (1usize..=3, 1usize..=2, 1usize..=2).prop_flat_map(|(ns, na, no)| {
        let a = proptest::option::weighted(0.5, 0..na);
        let s = move || proptest::option::weighted(0.5, 0..ns);
        let o = proptest::option::weighted(0.5, 0..no);
        let p = prop_oneof![Just(0.0), Just(0.5), Just(1.0)];
        let v = prop_oneof![Just(-2.0), Just(0.0), Just(3.0)];
        let row = move |n: usize, x: BoxedStrategy<f64>| proptest::collection::vec(x, n);
        let entry = prop_oneof![
            a.clone().prop_map(Entry::TMatrixUniform),
            a.clone().prop_map(Entry::TIdentity),
            (a.clone(), s()).prop_map(|(a, s)| Entry::TRowUniform(a, s)),
            (a.clone(), s()).prop_map(|(a, s)| Entry::TRowReset(a, s)),
            (a.clone(), s(), row(ns, p.clone().boxed())).prop_map(|(a, s, v)| Entry::TRow(a, s, v)),
            (a.clone(), s(), s(), p.clone()).prop_map(|(a, s, n, p)| Entry::TOne(a, s, n, p)),
            a.clone().prop_map(Entry::OMatrixUniform),
            (a.clone(), s()).prop_map(|(a, s)| Entry::ORowUniform(a, s)),
            (a.clone(), s(), o.clone(), p.clone()).prop_map(|(a, s, o, p)| Entry::OOne(a, s, o, p)),
            (a.clone(), s(), s(), o.clone(), v.clone()).prop_map(|(a, s, n, o, v)| Entry::ROne(a, s, n, o, v)),
            (a.clone(), s(), s(), row(no, v.boxed())).prop_map(|(a, s, n, v)| Entry::RRow(a, s, n, v)),
        ];
        let prefix = proptest::bool::weighted(0.7);
        (Just(ns), Just(na), Just(no), prefix, proptest::collection::vec(entry, 0..24)).prop_map(
            |(ns, na, no, prefix, mut entries)| {
                if prefix {
                    entries.insert(0, Entry::OMatrixUniform(None));
                    entries.insert(0, Entry::TMatrixUniform(None));
                }
                (ns, na, no, entries)
            },
        )
    })
}

fn document(ns: usize, na: usize, no: usize, entries: &[Entry]) -> String {
    let body: Vec<String> = entries.iter().map(Entry::text).collect();
    format!("discount: 0.9\nvalues: reward\nstates: {ns}\nactions: {na}\nobservations: {no}\n{}\n", body.join("\n"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Wildcard-heavy documents read exactly as the format's semantics say: the reader agrees with a
    /// dense interpreter on T, O, R(s, a), the absorbing states, and on whether the document is valid.
    #[test]
    fn wildcard_entries_agree_with_a_dense_reference((ns, na, no, entries) in arb_case()) {
        let text = document(ns, na, no, &entries);
        let reference = Reference::run(ns, na, no, &entries);
        let read = format::parse_str(&text);
        prop_assert_eq!(read.is_ok(), reference.valid(), "{:?}\n{}", read.as_ref().err(), text);
        let Ok(m) = read else { return Ok(()) };
        for a in 0..na {
            for s in 0..ns {
                let t = reference.t[a][s].as_ref().expect("valid");
                let sum: f64 = t.iter().sum();
                let got = m.transition_dense(s, a);
                for j in 0..ns {
                    prop_assert!((got[j] - t[j] / sum).abs() < 1e-12, "T(s={}, a={}) {:?} vs {:?}\n{}", s, a, got, t, text);
                }
                let o = reference.o[a][s].as_ref().expect("valid");
                let sum: f64 = o.iter().sum();
                let got = m.observation_dense(a, s);
                for j in 0..no {
                    prop_assert!((got[j] - o[j] / sum).abs() < 1e-12, "O(a={}, s'={})\n{}", a, s, text);
                }
            }
        }
        for a in 0..na {
            for s in 0..ns {
                let mut r = 0.0;
                for n in 0..ns {
                    for o in 0..no {
                        r += m.transition_dense(s, a)[n] * m.observation_dense(a, n)[o] * reference.r[a][s][n][o];
                    }
                }
                prop_assert!((m.reward(s, a) - r).abs() < 1e-9, "R(s={}, a={}) = {} vs {}\n{}", s, a, m.reward(s, a), r, text);
            }
        }
        for s in 0..ns {
            let absorbing = (0..na).all(|a| m.transition_dense(s, a)[s] == 1.0 && m.reward(s, a) == 0.0);
            prop_assert_eq!(m.is_terminal(&s), absorbing, "state {}\n{}", s, text);
        }
        // What the reader produced survives writing and reading back unchanged.
        let again = format::parse_str(&format::try_to_string(&m).expect("writable")).expect("reads back");
        prop_assert_eq!(again, m);
    }
}

// ----- many wildcard lines, many states -----

/// 200 `T: * uniform` lines (and as many O and R wildcards) on a model of a few hundred states: each
/// line sets a base per row instead of |S|² cells, so this reads in a moment; the result is right.
#[test]
fn two_hundred_uniform_lines_read_right() {
    let ns = 400;
    let mut text = format!("discount: 0.95 values: reward states: {ns} actions: a b c observations: 2\n");
    for i in 0..200 {
        text.push_str("T: * uniform\nO: * uniform\n");
        text.push_str(&format!("R: * : * : * : * {i}\n"));
    }
    // Then sparse overrides on top of the last wildcards.
    text.push_str("T: b identity\nT: c : 7 : * 0\nT: c : 7 : 3 1\nO: a : * : 0 1\nO: a : * : 1 0\n");
    let m = format::parse_str(&text).unwrap();
    assert_eq!(m.state_count(), ns);
    for s in [0, 199, 399] {
        let row = m.transition(s, 0);
        assert_eq!(row.len(), ns);
        assert!(row.iter().all(|&(_, p)| (p - 1.0 / ns as f64).abs() < 1e-12));
        assert_eq!(row.iter().fold(0.0, |acc, e| acc + e.1), 1.0, "rows are made exact");
        assert_eq!(m.transition(s, 1), &[(s, 1.0)]);
        assert_eq!(m.reward(s, 0), 199.0);
        assert_eq!(m.observation(0, s), &[(0, 1.0)]);
        assert_eq!(m.observation(2, s), &[(0, 0.5), (1, 0.5)]);
    }
    assert_eq!(m.transition(7, 2), &[(3, 1.0)]);
    assert_eq!(m.transition(8, 2).len(), ns);
}

/// A sparse chain of 30 000 states (|S|² would be 9·10⁸ cells): it reads, holding two entries per
/// row, and the model keeps exactly those.
#[test]
fn a_sparse_model_of_thirty_thousand_states_reads() {
    let ns = 30_000;
    let mut text = format!("discount: 0.95 values: reward states: {ns} actions: go stay observations: 2\n");
    text.push_str("start: 0\nT: stay identity\nO: * : * : 0 1\n");
    for s in 0..ns - 1 {
        text.push_str(&format!("T: go : {s} : {} 0.75\nT: go : {s} : {s} 0.25\n", s + 1));
    }
    text.push_str(&format!("T: go : {} : {} 1\nO: * : {} uniform\nR: go : * : * : * -1\n", ns - 1, ns - 1, ns - 1));
    text.push_str(&format!("R: * : {} : * : * 0\n", ns - 1));
    let m = format::parse_str(&text).unwrap();
    assert_eq!(m.transition(10, 0), &[(10, 0.25), (11, 0.75)]);
    assert_eq!(m.reward(10, 0), -1.0);
    assert_eq!(m.initial_belief()[0], 1.0);
    assert!(m.is_terminal(&(ns - 1)), "the end of the chain is absorbing");
    assert!(!m.is_terminal(&0));
    assert_eq!(m.absorbing_states(), vec![ns - 1]);
}

// ----- limits -----

fn message(e: &Error) -> String {
    e.to_string()
}

#[test]
fn limits_are_named_with_how_to_raise_them() {
    let text = "discount: 0.9 values: reward states: 300 actions: 1 observations: 1 T: * uniform O: * uniform";
    let tight = ReadLimits { max_nonzeros: 50_000, ..ReadLimits::default() };
    let e = format::parse_str_with(text, &tight).unwrap_err();
    assert!(matches!(e, Error::Parse { line: 1, column: 69, .. }), "{e}");
    assert!(message(&e).contains("ReadLimits::max_nonzeros") && message(&e).contains("read_file_with"), "{e}");
    assert!(format::parse_str_with(text, &ReadLimits { max_nonzeros: 100_000, ..tight }).is_ok());

    let few = ReadLimits { max_count: 100, ..ReadLimits::default() };
    let e = format::parse_str_with(text, &few).unwrap_err();
    assert!(matches!(e, Error::Parse { line: 1, column: 38, .. }) && message(&e).contains("max_count"), "{e}");

    let short = ReadLimits { max_bytes: 10, ..ReadLimits::default() };
    let e = format::parse_str_with(text, &short).unwrap_err();
    assert!(message(&e).contains("ReadLimits::max_bytes"), "{e}");
}

#[test]
fn streams_stop_at_the_byte_cap_and_at_nul_bytes() {
    // An endless stream of valid-looking text stops at the cap.
    let limits = ReadLimits { max_bytes: 1 << 20, ..ReadLimits::default() };
    let e = format::read_from(std::io::repeat(b'#'), &limits).unwrap_err();
    assert!(message(&e).contains("1048576 bytes"), "{e}");
    // /dev/zero-like input is refused at the first chunk, at its place.
    let mut zeros = b"discount: 0.9\n  ".to_vec();
    zeros.resize(zeros.len() + (1 << 20), 0);
    let e = format::read_from(&zeros[..], &ReadLimits::default()).unwrap_err();
    assert!(matches!(e, Error::Parse { line: 2, column: 3, .. }) && message(&e).contains("NUL"), "{e}");
    let e = format::parse_bytes(&zeros).unwrap_err();
    assert!(matches!(e, Error::Parse { line: 2, column: 3, .. }), "{e}");
}

#[cfg(unix)]
#[test]
fn dev_zero_is_refused_at_once() {
    let e = format::read_file("/dev/zero").unwrap_err();
    assert!(
        matches!(&e, Error::Parse { file: Some(f), line: 1, column: 1, .. } if f == &PathBuf::from("/dev/zero")),
        "{e}"
    );
}

// ----- absorbing states -----

/// A `term` state that every action keeps with reward 0 ends episodes: the simulation of a policy
/// that declares at once takes one step, not the whole horizon.
#[test]
fn an_absorbing_term_state_is_terminal_and_ends_simulations() {
    let m = format::parse_str(
        "discount: 0.95 values: reward states: left right term actions: look declare observations: l r none
         start: 0.5 0.5 0
         T: look identity
         T: declare : * : term 1
         O: * : * : none 1
         O: look : left 0.8 0.2 0
         O: look : right 0.2 0.8 0
         R: declare : left : * : * 10
         R: declare : right : * : * -5
         R: look : * : * : * -1
         R: * : term : * : * 0",
    )
    .unwrap();
    assert!(m.is_terminal(&2) && !m.is_terminal(&0) && !m.is_terminal(&1));
    let mut rng = <rand::rngs::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(7);
    use pomdp_core::Generative;
    let s = m.initial_state(&mut rng);
    let step = m.step(&s, &1, &mut rng);
    assert_eq!((step.next, step.terminal), (2, true));
    // Costing one step more would make the state not absorbing.
    let busy = format::parse_str(
        "discount: 0.95 values: reward states: 2 actions: 1 observations: 1 T: * identity O: * uniform
         R: * : 1 : * : * -1",
    )
    .unwrap();
    assert_eq!((busy.is_terminal(&0), busy.is_terminal(&1)), (true, false));
}

#[test]
fn the_recognition_fixture_reads_with_its_term_state() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/recog-37.pomdp");
    let m: FiniteModel = format::read_file(&path).unwrap();
    assert_eq!((m.state_count(), m.action_count(), m.observation_count()), (37, 7, 21));
    assert_eq!(m.absorbing_states(), vec![36]);
    assert!(m.is_terminal(&36));
    // Declaring the right class earns r_c = 10, a wrong one r_p = -5.
    let c1 = 5; // actions: cw ccw look0 look1 c0 c1 c2
    assert_eq!(m.reward(12, c1), 10.0); // state 12 = class 1, view 0, budget 0
    assert_eq!(m.reward(0, c1), -5.0);
    // Each state has at most two successors.
    assert!((0..37).all(|s| (0..7).all(|a| m.transition(s, a).len() <= 2)));
}
