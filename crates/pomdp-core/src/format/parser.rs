//! The `.pomdp` reader: tokens to a [`FiniteModel`].
//!
//! The grammar read here (`pomdp-solve`'s, with the relaxations listed in the module docs):
//!
//! ```text
//! file      := preamble entry*
//! preamble  := ( discount | values | states | actions | observations | start )*
//! discount  := "discount" ":" number                 in (0, 1]
//! values    := "values" ":" ( "reward" | "cost" )
//! states    := "states" ":" ( count | name+ )        likewise actions, observations
//! start     := "start" ":" ( "uniform" | state | prob{|S|} )
//!            | "start" ( "include" | "exclude" ) ":" state+
//! entry     := "T" ":" a ( ":" s ( ":" s' prob | row(|S|) ) | matrix(|S|, |S|) | "identity" )
//!            | "O" ":" a ( ":" s' ( ":" o prob | row(|O|) ) | matrix(|S|, |O|) )
//!            | "R" ":" a ":" s ( ":" s' ( ":" o number | number{|O|} ) | number{|S| |O|} )
//! row(n)    := "uniform" | "reset" (T rows only: T(s, a, .) = b0) | prob{n}
//! matrix    := "uniform" | prob{rows * cols}
//! a, s, o   := name | 0-based index | "*"
//! ```
//!
//! Entries write into tables in file order, so a later entry overwrites what an earlier one set
//! (`pomdp-solve`'s rule). Rows are checked once the whole file is read: every T(s, a, .) and
//! O(a, s', .) must sum to one within [`ROW_TOLERANCE`].

use std::collections::{HashMap, VecDeque};
use std::ops::Range;

use super::lexer::{Kind, Lexer, Token};
use super::{ReadLimits, parse_error};
use crate::finite::Csr;
use crate::{Error, FiniteModel, Names, ROW_TOLERANCE, Result};

/// Words with a meaning in the format; none of them may name a state, action or observation.
pub(crate) const KEYWORDS: &[&str] = &[
    "discount",
    "values",
    "states",
    "actions",
    "observations",
    "start",
    "include",
    "exclude",
    "T",
    "O",
    "R",
    "uniform",
    "identity",
    "reset",
    "reward",
    "cost",
];

/// The three finite sets a reference may point into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Space {
    State,
    Action,
    Observation,
}

impl Space {
    fn noun(self) -> &'static str {
        match self {
            Space::State => "state",
            Space::Action => "action",
            Space::Observation => "observation",
        }
    }
    fn keyword(self) -> &'static str {
        match self {
            Space::State => "states",
            Space::Action => "actions",
            Space::Observation => "observations",
        }
    }
}

/// A declared set: its size, its names if it was given by names, and where it was declared.
#[derive(Debug)]
struct Decl {
    count: usize,
    names: Option<Vec<String>>,
    index: HashMap<String, usize>,
    line: usize,
    column: usize,
}

impl Decl {
    fn label(&self, i: usize) -> String {
        match self.names.as_ref().and_then(|n| n.get(i)) {
            Some(name) => name.clone(),
            None => i.to_string(),
        }
    }
}

/// `*` (every index) or one index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sel {
    All,
    One(usize),
}

impl Sel {
    fn range(self, count: usize) -> Range<usize> {
        match self {
            Sel::All => 0..count,
            Sel::One(i) => i..i + 1,
        }
    }
}

/// What every index of a probability row holds unless overridden.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Base {
    /// No entry has touched the row.
    Unset,
    /// The same value everywhere (0 for a row written entry by entry, 1/n for `uniform`).
    Const(f64),
    /// The start distribution (`reset`).
    Start,
}

/// A T or O row as the entries left it: a base, overridden at the indices of `over` (increasing, each
/// once). Wildcard entries replace the base in O(1); single entries insert into `over`.
#[derive(Debug, Clone)]
struct ProbRow {
    base: Base,
    over: Vec<(usize, f64)>,
}

impl ProbRow {
    const UNSET: ProbRow = ProbRow { base: Base::Unset, over: Vec::new() };

    /// Every index takes the base; returns the change in entries held.
    fn set_all(&mut self, base: Base) -> isize {
        let freed = self.over.len() as isize;
        self.base = base;
        self.over = Vec::new();
        -freed
    }

    /// The row becomes `entries` (increasing indices) over zeros; returns the change in entries held.
    fn set_sparse(&mut self, entries: Vec<(usize, f64)>) -> isize {
        let delta = entries.len() as isize - self.over.len() as isize;
        self.base = Base::Const(0.0);
        self.over = entries;
        delta
    }

    /// Set one index; returns the change in entries held (1 for a new index, 0 for an overwrite).
    fn set_one(&mut self, j: usize, p: f64) -> isize {
        if self.base == Base::Unset {
            self.base = Base::Const(0.0);
        }
        set_sorted(&mut self.over, j, p)
    }

    /// Call `f(j, p)` for every positive entry in index order; `b0` is the start distribution (sparse).
    fn for_each_nonzero(&self, n: usize, b0: &[(usize, f64)], mut f: impl FnMut(usize, f64)) {
        match self.base {
            Base::Const(c) if c > 0.0 => {
                let mut over = self.over.iter().peekable();
                for j in 0..n {
                    let p = match over.peek() {
                        Some(&&(i, p)) if i == j => {
                            over.next();
                            p
                        }
                        _ => c,
                    };
                    if p > 0.0 {
                        f(j, p);
                    }
                }
            }
            Base::Start => {
                // Merge the start distribution's support with the overrides (which win).
                let (mut i, mut o) = (0, 0);
                loop {
                    let (next_b, next_o) = (b0.get(i).map(|e| e.0), self.over.get(o).map(|e| e.0));
                    let (j, p) = match (next_b, next_o) {
                        (None, None) => break,
                        (Some(x), Some(y)) if y <= x => {
                            o += 1;
                            if x == y {
                                i += 1;
                            }
                            (y, self.over[o - 1].1)
                        }
                        (Some(x), _) => {
                            i += 1;
                            (x, b0[i - 1].1)
                        }
                        (None, Some(y)) => {
                            o += 1;
                            (y, self.over[o - 1].1)
                        }
                    };
                    if p > 0.0 {
                        f(j, p);
                    }
                }
            }
            _ => {
                for &(j, p) in &self.over {
                    if p > 0.0 {
                        f(j, p);
                    }
                }
            }
        }
    }

    /// The number of positive entries, in O(|over|) for constant bases.
    fn nonzeros(&self, n: usize, b0: &[(usize, f64)]) -> usize {
        match self.base {
            Base::Const(c) if c > 0.0 => n - self.over.iter().filter(|e| e.1 <= 0.0).count(),
            Base::Start => {
                let mut count = 0;
                self.for_each_nonzero(n, b0, |_, _| count += 1);
                count
            }
            _ => self.over.iter().filter(|e| e.1 > 0.0).count(),
        }
    }
}

/// Set `(j, v)` in a list kept sorted by index; returns 1 when `j` is new, 0 when it was overwritten.
/// Appending in increasing order (the usual file order) costs O(1).
fn set_sorted<V>(list: &mut Vec<(usize, V)>, j: usize, v: V) -> isize {
    match list.last_mut() {
        None => {
            list.push((j, v));
            return 1;
        }
        Some(last) if last.0 < j => {
            list.push((j, v));
            return 1;
        }
        Some(last) if last.0 == j => {
            last.1 = v;
            return 0;
        }
        Some(_) => {}
    }
    match list.binary_search_by_key(&j, |e| e.0) {
        Ok(i) => {
            list[i].1 = v;
            0
        }
        Err(i) => {
            list.insert(i, (j, v));
            1
        }
    }
}

/// R(a, s, s', .): a value for every observation, overridden at some.
#[derive(Debug, Clone, PartialEq)]
struct RRow {
    base: f64,
    over: Vec<(usize, f64)>,
}

impl RRow {
    fn constant(v: f64) -> Self {
        RRow { base: v, over: Vec::new() }
    }

    fn get(&self, o: usize) -> f64 {
        match self.over.binary_search_by_key(&o, |e| e.0) {
            Ok(i) => self.over[i].1,
            Err(_) => self.base,
        }
    }

    /// Σ_o O(o) R(o) for a sparse observation row (exactly the base when nothing overrides it).
    fn expectation(&self, obs: &[(usize, f64)]) -> f64 {
        if self.over.is_empty() {
            return self.base;
        }
        obs.iter().map(|&(o, q)| q * self.get(o)).sum()
    }
}

/// R(a, s, ., .) for one (action, start state): a row for every next state, overridden at some.
#[derive(Debug, Clone)]
struct RBlock {
    base: RRow,
    over: Vec<(usize, RRow)>,
}

impl RBlock {
    const ZERO: RBlock = RBlock { base: RRow { base: 0.0, over: Vec::new() }, over: Vec::new() };

    /// Entries held beyond the constant base.
    fn cells(&self) -> usize {
        self.base.over.len() + self.over.iter().map(|(_, r)| 1 + r.over.len()).sum::<usize>()
    }

    /// The row of next state `n`, created from the base when absent.
    fn row_mut(&mut self, n: usize) -> &mut RRow {
        let i = match self.over.binary_search_by_key(&n, |e| e.0) {
            Ok(i) => i,
            Err(i) => {
                self.over.insert(i, (n, self.base.clone()));
                i
            }
        };
        &mut self.over[i].1
    }

    fn row(&self, n: usize) -> &RRow {
        match self.over.binary_search_by_key(&n, |e| e.0) {
            Ok(i) => &self.over[i].1,
            Err(_) => &self.base,
        }
    }
}

/// What one (action, state) row of the tables costs, in table entries of [`ReadLimits::max_nonzeros`].
const ROW_COST: usize = 8;

/// The sizes once the preamble is complete, and the tables being filled. Nothing here is |S|² in size:
/// rows hold what the entries set, and wildcards set bases.
struct Tables {
    ns: usize,
    na: usize,
    no: usize,
    /// Row `a * ns + s`: T(s, a, .).
    t: Vec<ProbRow>,
    /// Where the last entry that wrote into each T row starts.
    t_at: Vec<(u32, u32)>,
    /// Row `a * ns + s'`: O(a, s', .).
    o: Vec<ProbRow>,
    o_at: Vec<(u32, u32)>,
    /// Block `a * ns + s`.
    r: Vec<RBlock>,
    /// Entries held by all of the above beyond their bases, kept within the nonzero limit.
    held: usize,
    /// The limit on `held` (and on the nonzeros of the finished model).
    max_nonzeros: usize,
}

fn place(at: (usize, usize)) -> (u32, u32) {
    (u32::try_from(at.0).unwrap_or(u32::MAX), u32::try_from(at.1).unwrap_or(u32::MAX))
}

impl Tables {
    fn new(ns: usize, na: usize, no: usize, max_nonzeros: usize) -> Self {
        Tables {
            ns,
            na,
            no,
            t: vec![ProbRow::UNSET; na * ns],
            t_at: vec![(0, 0); na * ns],
            o: vec![ProbRow::UNSET; na * ns],
            o_at: vec![(0, 0); na * ns],
            r: vec![RBlock::ZERO; na * ns],
            held: 0,
            max_nonzeros,
        }
    }

    /// Account for a change in entries held, refusing to go past the limit.
    fn hold(&mut self, delta: isize, at: (usize, usize)) -> Result<()> {
        self.held = self.held.saturating_add_signed(delta);
        if self.held > self.max_nonzeros {
            return Err(too_many_nonzeros(at, self.held, self.max_nonzeros));
        }
        Ok(())
    }

    /// Apply `f` to T(s, a, .) for every (a, s) selected.
    fn t_rows(&mut self, a: Sel, s: Sel, at: (usize, usize), mut f: impl FnMut(&mut ProbRow) -> isize) -> Result<()> {
        for ai in a.range(self.na) {
            for si in s.range(self.ns) {
                let i = ai * self.ns + si;
                self.t_at[i] = place(at);
                let d = f(&mut self.t[i]);
                self.hold(d, at)?;
            }
        }
        Ok(())
    }

    /// Apply `f` to O(a, s', .) for every (a, s') selected.
    fn o_rows(&mut self, a: Sel, s: Sel, at: (usize, usize), mut f: impl FnMut(&mut ProbRow) -> isize) -> Result<()> {
        for ai in a.range(self.na) {
            for si in s.range(self.ns) {
                let i = ai * self.ns + si;
                self.o_at[i] = place(at);
                let d = f(&mut self.o[i]);
                self.hold(d, at)?;
            }
        }
        Ok(())
    }

    /// Apply `f` to the reward block of every (a, s) selected, keeping count of the cells held.
    fn r_blocks(&mut self, a: Sel, s: Sel, at: (usize, usize), mut f: impl FnMut(&mut RBlock)) -> Result<()> {
        for ai in a.range(self.na) {
            for si in s.range(self.ns) {
                let block = &mut self.r[ai * self.ns + si];
                let before = block.cells() as isize;
                f(block);
                let d = block.cells() as isize - before;
                self.hold(d, at)?;
            }
        }
        Ok(())
    }

    /// Set R(a, s, s', o) = v for every index the selections cover.
    fn r_single(&mut self, sel: [Sel; 4], v: f64, at: (usize, usize)) -> Result<()> {
        let [sa, ss, sn, so] = sel;
        self.r_blocks(sa, ss, at, |block| match (sn, so) {
            (Sel::All, Sel::All) => *block = RBlock { base: RRow::constant(v), over: Vec::new() },
            (Sel::All, Sel::One(o)) => {
                set_sorted(&mut block.base.over, o, v);
                for (_, row) in &mut block.over {
                    set_sorted(&mut row.over, o, v);
                }
            }
            (Sel::One(n), Sel::All) => *block.row_mut(n) = RRow::constant(v),
            (Sel::One(n), Sel::One(o)) => {
                set_sorted(&mut block.row_mut(n).over, o, v);
            }
        })
    }

    /// Set R(a, s, s', .) = `row` for every (a, s, s') the selections cover.
    fn r_row(&mut self, sel: [Sel; 3], row: &RRow, at: (usize, usize)) -> Result<()> {
        let [sa, ss, sn] = sel;
        self.r_blocks(sa, ss, at, |block| match sn {
            Sel::All => *block = RBlock { base: row.clone(), over: Vec::new() },
            Sel::One(n) => *block.row_mut(n) = row.clone(),
        })
    }
}

fn too_many_nonzeros(at: (usize, usize), got: usize, limit: usize) -> Error {
    parse_error(
        at.0,
        at.1,
        format!(
            "the model would hold {got} table entries, more than the limit of {limit} \
             (ReadLimits::max_nonzeros; raise it by reading with format::read_file_with or \
             format::parse_str_with and a larger limit)"
        ),
    )
}

/// A row of values as an [`RRow`]: zeros as the base, the other values as overrides.
fn sparse_values(values: &[f64]) -> RRow {
    RRow { base: 0.0, over: values.iter().copied().enumerate().filter(|e| e.1 != 0.0).collect() }
}

/// Which kind of value a list of numbers holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum NumKind {
    Probability,
    Real,
}

/// Whether rewards are rewards or costs (`values:`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Values {
    Reward,
    Cost,
}

/// A preamble item seen, with where.
type Seen<T> = Option<(T, usize, usize)>;

/// The parse state: the tokens and a cursor, the preamble seen so far, the tables once the body began.
struct Parser<'a> {
    lexer: Lexer<'a>,
    /// Tokens read from the lexer but not consumed yet (at most two: the parser looks one token
    /// past the next).
    ahead: VecDeque<Token<'a>>,
    /// The lexical error that stopped the scan, reported when the parser reaches it.
    lex_error: Option<Error>,
    discount: Seen<f64>,
    values: Seen<Values>,
    states: Option<Decl>,
    actions: Option<Decl>,
    observations: Option<Decl>,
    start: Seen<Vec<f64>>,
    /// The tables, allocated by `begin_body` when the first entry comes (empty before).
    tables: Tables,
    body: bool,
    limits: ReadLimits,
}

/// Parse a document held in memory.
pub(crate) fn parse(src: &str, limits: &ReadLimits) -> Result<FiniteModel> {
    read_entries(src, limits)?.finish()
}

/// Read every entry of a document into tables that no longer borrow it, so that the caller may free
/// the text before the model is materialised.
pub(crate) fn read_entries(src: &str, limits: &ReadLimits) -> Result<Entries> {
    let mut p = Parser {
        lexer: Lexer::new(src),
        ahead: VecDeque::with_capacity(2),
        lex_error: None,
        discount: None,
        values: None,
        states: None,
        actions: None,
        observations: None,
        start: None,
        tables: Tables::new(0, 0, 0, 0),
        body: false,
        limits: *limits,
    };
    p.document()?;
    p.into_entries()
}

/// A document's preamble and tables once every entry is read.
pub(crate) struct Entries {
    b0: Vec<f64>,
    tables: Tables,
    discount: f64,
    values: Values,
    states: Decl,
    actions: Decl,
    observations: Decl,
}

impl<'a> Parser<'a> {
    // ----- the cursor -----

    /// Read from the lexer until `k` tokens are waiting, the input ends or the lexer fails.
    fn fill(&mut self, k: usize) {
        while self.ahead.len() < k && self.lex_error.is_none() {
            match self.lexer.next_token() {
                Ok(Some(t)) => self.ahead.push_back(t),
                Ok(None) => break,
                Err(e) => self.lex_error = Some(e),
            }
        }
    }

    /// The next token, `None` at the end of the input, or the lexical error that ended the scan.
    fn peek(&mut self) -> Result<Option<Token<'a>>> {
        self.fill(1);
        match self.ahead.front() {
            Some(t) => Ok(Some(*t)),
            None => match &self.lex_error {
                Some(e) => Err(e.clone()),
                None => Ok(None),
            },
        }
    }

    /// The token `k` places ahead (`k` <= 1), without reporting a lexical error.
    fn peek_ahead(&mut self, k: usize) -> Option<Token<'a>> {
        self.fill(k + 1);
        self.ahead.get(k).copied()
    }

    fn bump(&mut self) {
        self.ahead.pop_front();
    }

    /// The next token, or an error naming `expected` at the end of the input.
    fn next(&mut self, expected: &str) -> Result<Token<'a>> {
        match self.peek()? {
            Some(t) => {
                self.bump();
                Ok(t)
            }
            None => Err(self.eof_error(expected)),
        }
    }

    /// An error at the end of the input (where the lexer stands once the input is exhausted).
    fn eof_error(&self, expected: &str) -> Error {
        let (line, column) = self.lexer.position();
        parse_error(line, column, format!("unexpected end of input: expected {expected}"))
    }

    fn expect_colon(&mut self, context: &str) -> Result<()> {
        let t = self.next(&format!("`:` {context}"))?;
        if t.kind == Kind::Colon { Ok(()) } else { Err(at(&t, format!("expected `:` {context}, found `{}`", t.text))) }
    }

    fn next_is_colon(&mut self) -> Result<bool> {
        Ok(self.peek()?.is_some_and(|t| t.kind == Kind::Colon))
    }

    // ----- the document -----

    fn document(&mut self) -> Result<()> {
        while let Some(t) = self.peek()? {
            let word = if t.kind == Kind::Ident { t.text } else { "" };
            let is_item = self.peek_ahead(1).is_some_and(|n| n.kind == Kind::Colon)
                || (word == "start"
                    && self.peek_ahead(1).is_some_and(|n| n.is_word("include") || n.is_word("exclude")));
            match word {
                "discount" | "values" | "states" | "actions" | "observations" | "start" if is_item => {
                    if self.body {
                        return Err(at(
                            &t,
                            format!("`{word}:` belongs to the preamble, which must come before every T, O and R entry"),
                        ));
                    }
                    self.bump();
                    match word {
                        "discount" => self.discount_item(&t)?,
                        "values" => self.values_item(&t)?,
                        "states" => self.declaration(&t, Space::State)?,
                        "actions" => self.declaration(&t, Space::Action)?,
                        "observations" => self.declaration(&t, Space::Observation)?,
                        _ => self.start_item(&t)?,
                    }
                }
                "T" | "O" | "R" if is_item => {
                    self.begin_body(&t)?;
                    self.bump();
                    self.bump(); // the colon
                    match word {
                        "T" => self.transition_entry(&t)?,
                        "O" => self.observation_entry(&t)?,
                        _ => self.reward_entry(&t)?,
                    }
                }
                _ => {
                    if self.peek_ahead(1).is_none() {
                        // The scan stopped right after this token: report the bad character, or the
                        // truncation of an item that has only begun.
                        if let Some(e) = &self.lex_error {
                            return Err(e.clone());
                        }
                        if KEYWORDS.contains(&word) {
                            return Err(self.eof_error(&format!("`:` after `{word}`")));
                        }
                    }
                    let message = if t.number().is_some() {
                        format!("unexpected number `{}`: too many numbers for the entry before it", t.text)
                    } else {
                        format!(
                            "unexpected `{}`: expected a preamble item (discount:, values:, states:, actions:, \
                             observations:, start:) or an entry (T:, O:, R:)",
                            t.text
                        )
                    };
                    return Err(at(&t, message));
                }
            }
        }
        Ok(())
    }

    /// Refuse a second occurrence of a preamble item.
    fn once<T>(seen: &Seen<T>, t: &Token<'_>) -> Result<()> {
        match seen {
            Some((_, line, column)) => {
                Err(at(t, format!("`{}:` is given twice (first at line {line}, column {column})", t.text)))
            }
            None => Ok(()),
        }
    }

    fn discount_item(&mut self, kw: &Token<'a>) -> Result<()> {
        Self::once(&self.discount, kw)?;
        self.expect_colon("after `discount`")?;
        let t = self.next("the discount factor")?;
        match t.number() {
            Some(d) if d > 0.0 && d <= 1.0 => {
                self.discount = Some((d, kw.line, kw.column));
                Ok(())
            }
            Some(d) => Err(at(&t, format!("discount {d} is outside (0, 1]"))),
            None => Err(at(&t, format!("expected the discount factor, found `{}`", t.text))),
        }
    }

    fn values_item(&mut self, kw: &Token<'a>) -> Result<()> {
        Self::once(&self.values, kw)?;
        self.expect_colon("after `values`")?;
        let t = self.next("`reward` or `cost`")?;
        let v = match t.text {
            "reward" if t.kind == Kind::Ident => Values::Reward,
            "cost" if t.kind == Kind::Ident => Values::Cost,
            other => return Err(at(&t, format!("expected `reward` or `cost` after `values:`, found `{other}`"))),
        };
        self.values = Some((v, kw.line, kw.column));
        Ok(())
    }

    fn decl(&self, space: Space) -> Option<&Decl> {
        match space {
            Space::State => self.states.as_ref(),
            Space::Action => self.actions.as_ref(),
            Space::Observation => self.observations.as_ref(),
        }
    }

    /// `states: N` or `states: name name ...` (likewise actions, observations).
    fn declaration(&mut self, kw: &Token<'a>, space: Space) -> Result<()> {
        if let Some(d) = self.decl(space) {
            return Err(at(
                kw,
                format!("`{}:` is given twice (first at line {}, column {})", kw.text, d.line, d.column),
            ));
        }
        self.expect_colon(&format!("after `{}`", space.keyword()))?;
        let first = self.next(&format!("a count or a list of {} names", space.noun()))?;
        let decl = if first.is_integer() {
            let max = self.limits.max_count;
            let count = match first.text.parse::<usize>() {
                Ok(n) if n <= max => n,
                _ => {
                    return Err(at(
                        &first,
                        format!(
                            "{} count {} exceeds the limit of {max} (ReadLimits::max_count; raise it by reading \
                             with format::read_file_with or format::parse_str_with)",
                            space.noun(),
                            first.text
                        ),
                    ));
                }
            };
            if count == 0 {
                return Err(at(&first, format!("a model needs at least one {}", space.noun())));
            }
            Decl { count, names: None, index: HashMap::new(), line: kw.line, column: kw.column }
        } else {
            let mut names = Vec::new();
            let mut index = HashMap::new();
            let mut t = first;
            loop {
                if t.kind != Kind::Ident {
                    return Err(at(
                        &t,
                        format!("expected a count or a list of {} names, found `{}`", space.noun(), t.text),
                    ));
                }
                if KEYWORDS.contains(&t.text) {
                    return Err(at(
                        &t,
                        format!("`{}` is a keyword of the format and cannot name a {}", t.text, space.noun()),
                    ));
                }
                if names.len() >= self.limits.max_count {
                    return Err(at(
                        &t,
                        format!(
                            "more than {} {} names (ReadLimits::max_count; raise it by reading with \
                             format::read_file_with or format::parse_str_with)",
                            self.limits.max_count,
                            space.noun()
                        ),
                    ));
                }
                if let Some(&j) = index.get(t.text) {
                    return Err(at(
                        &t,
                        format!("{} name `{}` is given twice (first as number {j})", space.noun(), t.text),
                    ));
                }
                index.insert(t.text.to_string(), names.len());
                names.push(t.text.to_string());
                // The list goes on while the next token is a name that does not start an item.
                match (self.peek()?, self.peek_ahead(1)) {
                    (Some(n), after) if n.kind == Kind::Ident => {
                        let starts_item = after.is_some_and(|a| a.kind == Kind::Colon)
                            || (n.text == "start"
                                && after.is_some_and(|a| a.is_word("include") || a.is_word("exclude")));
                        if starts_item {
                            break;
                        }
                        self.bump();
                        t = n;
                    }
                    _ => break,
                }
            }
            Decl { count: names.len(), names: Some(names), index, line: kw.line, column: kw.column }
        };
        match space {
            Space::State => self.states = Some(decl),
            Space::Action => self.actions = Some(decl),
            Space::Observation => self.observations = Some(decl),
        }
        Ok(())
    }

    /// A reference to a state, action or observation: a name, an index or (when `wildcard`) `*`.
    fn reference(&mut self, space: Space, wildcard: bool) -> Result<Sel> {
        let what = if wildcard {
            format!("{} (a name, an index or *)", space.noun())
        } else {
            format!("{} (a name or an index)", space.noun())
        };
        let t = self.next(&format!("a {what}"))?;
        let Some(decl) = self.decl(space) else {
            return Err(at(&t, format!("`{}:` must be declared before it is used", space.keyword())));
        };
        match t.kind {
            Kind::Star if wildcard => Ok(Sel::All),
            Kind::Ident => match decl.index.get(t.text) {
                Some(&i) => Ok(Sel::One(i)),
                None if decl.names.is_none() => Err(at(
                    &t,
                    format!(
                        "unknown {} `{}`: the {} were only counted, refer to them by index 0..{}",
                        space.noun(),
                        t.text,
                        space.keyword(),
                        decl.count - 1
                    ),
                )),
                None => Err(at(&t, format!("unknown {} `{}`", space.noun(), t.text))),
            },
            Kind::Number(_) if t.is_integer() => match t.text.parse::<usize>() {
                Ok(i) if i < decl.count => Ok(Sel::One(i)),
                _ => {
                    Err(at(&t, format!("{} index {} is out of range (there are {})", space.noun(), t.text, decl.count)))
                }
            },
            _ => Err(at(&t, format!("expected a {what}, found `{}`", t.text))),
        }
    }

    /// `start: ...`, `start include: ...`, `start exclude: ...`.
    fn start_item(&mut self, kw: &Token<'a>) -> Result<()> {
        Self::once(&self.start, kw)?;
        let Some(ns) = self.states.as_ref().map(|d| d.count) else {
            return Err(at(kw, "`states:` must come before `start`".to_string()));
        };
        let head = self.next("`:`, `include` or `exclude` after `start`")?;
        let b0 = if head.is_word("include") || head.is_word("exclude") {
            self.expect_colon(&format!("after `start {}`", head.text))?;
            let include = head.is_word("include");
            let mut chosen = vec![!include; ns];
            let mut listed = 0usize;
            loop {
                let more = match self.peek()? {
                    Some(n) => {
                        (n.kind == Kind::Ident && !KEYWORDS.contains(&n.text) || n.is_integer())
                            && !self.peek_ahead(1).is_some_and(|a| a.kind == Kind::Colon)
                    }
                    None => false,
                };
                if !more {
                    break;
                }
                if let Sel::One(s) = self.reference(Space::State, false)? {
                    chosen[s] = include;
                }
                listed += 1;
            }
            if listed == 0 {
                return Err(match self.peek()? {
                    Some(n) => at(&n, format!("expected at least one state after `start {}:`", head.text)),
                    None => self.eof_error(&format!("at least one state after `start {}:`", head.text)),
                });
            }
            let k = chosen.iter().filter(|&&c| c).count();
            if k == 0 {
                return Err(at(kw, "`start exclude:` excludes every state".to_string()));
            }
            let p = 1.0 / k as f64;
            chosen.iter().map(|&c| if c { p } else { 0.0 }).collect()
        } else if head.kind == Kind::Colon {
            let t = self.peek()?.ok_or_else(|| self.eof_error("the start distribution"))?;
            let single_index = ns >= 2 && t.is_integer() && self.peek_ahead(1).is_none_or(|n| n.number().is_none());
            if t.is_word("uniform") {
                self.bump();
                vec![1.0 / ns as f64; ns]
            } else if t.kind == Kind::Ident || single_index {
                let Sel::One(s) = self.reference(Space::State, false)? else {
                    return Err(at(&t, "expected one state".to_string()));
                };
                let mut b = vec![0.0; ns];
                b[s] = 1.0;
                b
            } else {
                let b = self.numbers(ns, NumKind::Probability, "the start distribution")?;
                let entries: Vec<(usize, f64)> = b.iter().copied().enumerate().collect();
                check_sum(&entries, "the start distribution", (kw.line, kw.column))?;
                b
            }
        } else {
            return Err(at(
                &head,
                format!("expected `:`, `include` or `exclude` after `start`, found `{}`", head.text),
            ));
        };
        self.start = Some((b0, kw.line, kw.column));
        Ok(())
    }

    /// Check the preamble and allocate the tables when the first entry comes.
    fn begin_body(&mut self, first: &Token<'_>) -> Result<()> {
        if self.body {
            return Ok(());
        }
        let place = (first.line, first.column);
        let tables = self.check_preamble(place)?;
        self.tables = tables;
        self.body = true;
        Ok(())
    }

    fn check_preamble(&self, place: (usize, usize)) -> Result<Tables> {
        let missing = |what: &str| {
            parse_error(place.0, place.1, format!("the preamble has no `{what}` (it is required before any entry)"))
        };
        if self.discount.is_none() {
            return Err(missing("discount:"));
        }
        if self.values.is_none() {
            return Err(missing("values:"));
        }
        let (Some(s), Some(a), Some(o)) = (&self.states, &self.actions, &self.observations) else {
            let what = if self.states.is_none() {
                "states:"
            } else if self.actions.is_none() {
                "actions:"
            } else {
                "observations:"
            };
            return Err(missing(what));
        };
        let (ns, na, no) = (s.count, a.count, o.count);
        // The tables hold about 128 bytes per (action, state) row whatever the entries say, so each
        // row counts as ROW_COST entries against the limit.
        let rows = ns.checked_mul(na).and_then(|r| r.checked_mul(ROW_COST)).filter(|&c| c <= self.limits.max_nonzeros);
        let Some(_) = rows else {
            return Err(parse_error(
                s.line,
                s.column,
                format!(
                    "{ns} states and {na} actions make {} rows, which count as more than the {} table entries \
                     of ReadLimits::max_nonzeros ({ROW_COST} each); raise it by reading with \
                     format::read_file_with or format::parse_str_with",
                    ns.saturating_mul(na),
                    self.limits.max_nonzeros
                ),
            ));
        };
        Ok(Tables::new(ns, na, no, self.limits.max_nonzeros))
    }

    // ----- numbers -----

    /// Read exactly `n` numbers (probabilities in [0, 1] when `kind` says so), handing each to `f` with
    /// its position, then make sure no further number follows. Nothing is stored here, so a matrix of
    /// |S|² numbers costs only what `f` keeps.
    fn numbers_each(
        &mut self,
        n: usize,
        kind: NumKind,
        what: &str,
        mut f: impl FnMut(usize, f64) -> Result<()>,
    ) -> Result<()> {
        let mut got = 0;
        while got < n {
            let Some(t) = self.peek()? else {
                return Err(self.eof_error(&format!("{n} numbers for {what}, found {got}")));
            };
            let Some(x) = t.number() else {
                return Err(at(&t, format!("too few numbers: {what} needs {n}, found {got} before `{}`", t.text)));
            };
            if kind == NumKind::Probability {
                check_probability(&t, x)?;
            }
            self.bump();
            f(got, x)?;
            got += 1;
        }
        if let Some(t) = self.peek()?
            && t.number().is_some()
        {
            return Err(at(&t, format!("too many numbers: {what} takes {n}")));
        }
        Ok(())
    }

    /// [`Parser::numbers_each`] into a vector (`n` is at most a count, so this is one row).
    fn numbers(&mut self, n: usize, kind: NumKind, what: &str) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(n.min(4096));
        self.numbers_each(n, kind, what, |_, x| {
            out.push(x);
            Ok(())
        })?;
        Ok(out)
    }

    /// A matrix of `rows` x `cols` numbers as sparse rows (the nonzero entries of each), refusing to
    /// keep more than the nonzero limit.
    fn sparse_matrix(
        &mut self,
        rows: usize,
        cols: usize,
        kind: NumKind,
        what: &str,
        here: (usize, usize),
    ) -> Result<Vec<Vec<(usize, f64)>>> {
        let mut out: Vec<Vec<(usize, f64)>> = vec![Vec::new(); rows];
        let (limit, held) = (self.limits.max_nonzeros, self.tables.held);
        let mut kept = 0usize;
        self.numbers_each(rows.saturating_mul(cols), kind, what, |k, x| {
            if x != 0.0 {
                kept += 1;
                if held.saturating_add(kept) > limit {
                    return Err(too_many_nonzeros(here, held.saturating_add(kept), limit));
                }
                out[k / cols].push((k % cols, x));
            }
            Ok(())
        })?;
        Ok(out)
    }

    // ----- entries -----

    /// The tables; `begin_body` has sized them before any entry is parsed.
    fn tables(&mut self) -> &mut Tables {
        debug_assert!(self.body, "entries are parsed only after begin_body");
        &mut self.tables
    }

    /// `T: a ...` (the `T` and `:` are consumed).
    fn transition_entry(&mut self, kw: &Token<'a>) -> Result<()> {
        let here = (kw.line, kw.column);
        let a = self.reference(Space::Action, true)?;
        let ns = self.tables().ns;
        if self.next_is_colon()? {
            self.bump();
            let s = self.reference(Space::State, true)?;
            if self.next_is_colon()? {
                self.bump();
                let s2 = self.reference(Space::State, true)?;
                let p = self.numbers(1, NumKind::Probability, "a single T entry")?[0];
                return self.tables().t_rows(a, s, here, |row| match s2 {
                    Sel::All => row.set_all(Base::Const(p)),
                    Sel::One(j) => row.set_one(j, p),
                });
            }
            let base = match self.peek()? {
                Some(t) if t.is_word("uniform") => {
                    self.bump();
                    Some(Base::Const(1.0 / ns as f64))
                }
                Some(t) if t.is_word("reset") => {
                    self.bump();
                    Some(Base::Start)
                }
                Some(t) if t.is_word("identity") => {
                    return Err(at(&t, "`identity` applies to a whole matrix (`T: action` then `identity`)".into()));
                }
                _ => None,
            };
            if let Some(base) = base {
                return self.tables().t_rows(a, s, here, |row| row.set_all(base));
            }
            let row = self.numbers(ns, NumKind::Probability, "a T row")?;
            let sparse: Vec<(usize, f64)> = row.into_iter().enumerate().filter(|e| e.1 != 0.0).collect();
            return self.tables().t_rows(a, s, here, |row| row.set_sparse(sparse.clone()));
        }
        match self.peek()? {
            Some(t) if t.is_word("uniform") => {
                self.bump();
                let base = Base::Const(1.0 / ns as f64);
                self.tables().t_rows(a, Sel::All, here, |row| row.set_all(base))
            }
            Some(t) if t.is_word("identity") => {
                self.bump();
                let tables = self.tables();
                for si in 0..ns {
                    tables.t_rows(a, Sel::One(si), here, |row| row.set_sparse(vec![(si, 1.0)]))?;
                }
                Ok(())
            }
            Some(t) if t.is_word("reset") => {
                Err(at(&t, "`reset` applies to one row (`T: action : state` then `reset`)".into()))
            }
            _ => {
                let m = self.sparse_matrix(ns, ns, NumKind::Probability, "a T matrix (|S| x |S|)", here)?;
                let tables = self.tables();
                for (si, row) in m.into_iter().enumerate() {
                    tables.t_rows(a, Sel::One(si), here, |r| r.set_sparse(row.clone()))?;
                }
                Ok(())
            }
        }
    }

    /// The start distribution as it stands (uniform when `start` was not given).
    fn start_belief(&self) -> Vec<f64> {
        match &self.start {
            Some((b, _, _)) => b.clone(),
            None => {
                let ns = self.states.as_ref().map_or(1, |d| d.count);
                vec![1.0 / ns as f64; ns]
            }
        }
    }

    /// `O: a ...` (the `O` and `:` are consumed).
    fn observation_entry(&mut self, kw: &Token<'a>) -> Result<()> {
        let here = (kw.line, kw.column);
        let a = self.reference(Space::Action, true)?;
        let (ns, no) = {
            let t = self.tables();
            (t.ns, t.no)
        };
        let reject_keywords = |t: &Token<'_>| -> Result<()> {
            match t.text {
                "identity" if t.kind == Kind::Ident => Err(at(t, "`identity` applies only to T matrices".into())),
                "reset" if t.kind == Kind::Ident => Err(at(t, "`reset` applies only to T rows".into())),
                _ => Ok(()),
            }
        };
        let uniform = Base::Const(1.0 / no as f64);
        if self.next_is_colon()? {
            self.bump();
            let s = self.reference(Space::State, true)?;
            if self.next_is_colon()? {
                self.bump();
                let o = self.reference(Space::Observation, true)?;
                let p = self.numbers(1, NumKind::Probability, "a single O entry")?[0];
                return self.tables().o_rows(a, s, here, |row| match o {
                    Sel::All => row.set_all(Base::Const(p)),
                    Sel::One(j) => row.set_one(j, p),
                });
            }
            match self.peek()? {
                Some(t) if t.is_word("uniform") => {
                    self.bump();
                    return self.tables().o_rows(a, s, here, |row| row.set_all(uniform));
                }
                Some(t) => reject_keywords(&t)?,
                None => {}
            }
            let row = self.numbers(no, NumKind::Probability, "an O row")?;
            let sparse: Vec<(usize, f64)> = row.into_iter().enumerate().filter(|e| e.1 != 0.0).collect();
            return self.tables().o_rows(a, s, here, |row| row.set_sparse(sparse.clone()));
        }
        match self.peek()? {
            Some(t) if t.is_word("uniform") => {
                self.bump();
                return self.tables().o_rows(a, Sel::All, here, |row| row.set_all(uniform));
            }
            Some(t) => reject_keywords(&t)?,
            None => {}
        }
        let m = self.sparse_matrix(ns, no, NumKind::Probability, "an O matrix (|S| x |O|)", here)?;
        let tables = self.tables();
        for (si, row) in m.into_iter().enumerate() {
            tables.o_rows(a, Sel::One(si), here, |r| r.set_sparse(row.clone()))?;
        }
        Ok(())
    }

    /// `R: a : s ...` (the `R` and `:` are consumed).
    fn reward_entry(&mut self, kw: &Token<'a>) -> Result<()> {
        let here = (kw.line, kw.column);
        let a = self.reference(Space::Action, true)?;
        self.expect_colon("after the action of an R entry (`R: action : state ...`)")?;
        let s = self.reference(Space::State, true)?;
        let (ns, no) = {
            let t = self.tables();
            (t.ns, t.no)
        };
        if self.next_is_colon()? {
            self.bump();
            let s2 = self.reference(Space::State, true)?;
            if self.next_is_colon()? {
                self.bump();
                let o = self.reference(Space::Observation, true)?;
                let v = self.numbers(1, NumKind::Real, "a single R entry")?[0];
                return self.tables().r_single([a, s, s2, o], v, here);
            }
            let row = self.numbers(no, NumKind::Real, "an R row (one value per observation)")?;
            return self.tables().r_row([a, s, s2], &sparse_values(&row), here);
        }
        let m = self.sparse_matrix(ns, no, NumKind::Real, "an R matrix (|S| x |O|)", here)?;
        let rows: Vec<(usize, RRow)> = m
            .into_iter()
            .enumerate()
            .filter(|(_, r)| !r.is_empty())
            .map(|(n, over)| (n, RRow { base: 0.0, over }))
            .collect();
        self.tables().r_blocks(a, s, here, |block| {
            *block = RBlock { base: RRow::constant(0.0), over: rows.clone() };
        })
    }

    // ----- the model -----

    fn into_entries(mut self) -> Result<Entries> {
        if !self.body {
            self.tables = self.check_preamble(self.lexer.position())?;
        }
        let b0 = self.start_belief();
        let tables = std::mem::replace(&mut self.tables, Tables::new(0, 0, 0, 0));
        let (Some((discount, ..)), Some((values, ..)), Some(states), Some(actions), Some(observations)) =
            (self.discount, self.values, self.states.take(), self.actions.take(), self.observations.take())
        else {
            return Err(parse_error(0, 0, "incomplete preamble".into()));
        };
        Ok(Entries { b0, tables, discount, values, states, actions, observations })
    }
}

impl Entries {
    /// Materialise the model: check every row, make it exact, compute R(s, a).
    pub(crate) fn finish(self) -> Result<FiniteModel> {
        let Entries { mut b0, tables, discount, values, states, actions, observations } = self;
        let Tables { ns, na, no, mut t, t_at, mut o, o_at, r, max_nonzeros, .. } = tables;
        make_exact_dense(&mut b0);
        let b0_sparse: Vec<(usize, f64)> = b0.iter().copied().enumerate().filter(|e| e.1 > 0.0).collect();
        // Count the entries first: nothing is allocated for a model beyond the limit, and the tables
        // are allocated once at their exact size.
        let (mut o_total, mut t_total) = (0usize, 0usize);
        for (i, row) in o.iter().enumerate() {
            o_total = o_total.saturating_add(row.nonzeros(no, &[]));
            if o_total > max_nonzeros {
                return Err(too_many_nonzeros((o_at[i].0 as usize, o_at[i].1 as usize), o_total, max_nonzeros));
            }
        }
        for (i, row) in t.iter().enumerate() {
            t_total = t_total.saturating_add(row.nonzeros(ns, &b0_sparse));
            if o_total.saturating_add(t_total) > max_nonzeros {
                let place = (t_at[i].0 as usize, t_at[i].1 as usize);
                return Err(too_many_nonzeros(place, o_total.saturating_add(t_total), max_nonzeros));
            }
        }
        // O first (rewards need it), in the model's order a * ns + s'.
        let mut o_csr = Csr::with_capacity(na * ns, o_total);
        for (i, row) in o.iter_mut().enumerate() {
            let (a, s) = (i / ns, i % ns);
            let what = || format!("O(a={}, s'={}, .)", actions.label(a), states.label(s));
            let place = (o_at[i].0 as usize, o_at[i].1 as usize);
            if row.base == Base::Unset {
                return Err(parse_error(
                    0,
                    0,
                    format!("{} is never given: every action and next state need an observation row", what()),
                ));
            }
            row.for_each_nonzero(no, &[], |j, p| o_csr.push(j, p));
            check_sum(o_csr.open_row_mut(), &what(), place)?;
            make_exact(o_csr.open_row_mut());
            o_csr.close_row();
            *row = ProbRow::UNSET;
        }
        drop(o);
        // T in the model's order s * na + a, with R(s, a) beside it:
        // R(s, a) = sum over s', o of T(s, a, s') O(a, s', o) R(a, s, s', o).
        let mut t_csr = Csr::with_capacity(na * ns, t_total);
        let mut rewards = Vec::with_capacity(ns * na);
        for s in 0..ns {
            for a in 0..na {
                let i = a * ns + s;
                let row = &mut t[i];
                let what = || format!("T(a={}, s={}, .)", actions.label(a), states.label(s));
                let place = (t_at[i].0 as usize, t_at[i].1 as usize);
                if row.base == Base::Unset {
                    return Err(parse_error(
                        0,
                        0,
                        format!("{} is never given: every action and state need a transition row", what()),
                    ));
                }
                row.for_each_nonzero(ns, &b0_sparse, |j, p| t_csr.push(j, p));
                check_sum(t_csr.open_row_mut(), &what(), place)?;
                make_exact(t_csr.open_row_mut());
                *row = ProbRow::UNSET;
                let block = &r[i];
                let v = if block.over.is_empty() && block.base.over.is_empty() {
                    block.base.base
                } else {
                    let mut acc = 0.0;
                    for &(n, p) in t_csr.open_row_mut().iter() {
                        acc += p * block.row(n).expectation(o_csr.row(a * ns + n));
                    }
                    acc
                };
                t_csr.close_row();
                let v = if values == Values::Cost { -v } else { v };
                if !v.is_finite() {
                    return Err(parse_error(
                        0,
                        0,
                        format!("R(s={}, a={}) is not finite ({v})", states.label(s), actions.label(a)),
                    ));
                }
                rewards.push(v);
            }
        }
        drop(t);
        drop(r);
        let model = FiniteModel::from_csr(ns, na, no, t_csr, o_csr, rewards, b0, discount)?;
        Ok(model
            .with_names(Names { states: states.names, actions: actions.names, observations: observations.names })?
            .with_absorbing_terminal())
    }
}

/// A parse error at a token.
fn at(t: &Token<'_>, message: String) -> Error {
    parse_error(t.line, t.column, message)
}

fn check_probability(t: &Token<'_>, x: f64) -> Result<()> {
    if x < 0.0 {
        return Err(at(t, format!("probability {} is negative", t.text)));
    }
    if x > 1.0 + ROW_TOLERANCE {
        return Err(at(t, format!("probability {} is above 1", t.text)));
    }
    Ok(())
}

/// The sum in index order, as [`FiniteModel::from_parts`] computes it.
fn sequential_sum(row: &[(usize, f64)]) -> f64 {
    let mut s = 0.0;
    for &(_, p) in row {
        s += p;
    }
    s
}

fn check_sum(row: &[(usize, f64)], what: &str, place: (usize, usize)) -> Result<()> {
    let sum = sequential_sum(row);
    if (sum - 1.0).abs() > ROW_TOLERANCE {
        let whence = if place.0 > 0 { " (as left by the entry here)" } else { "" };
        return Err(parse_error(
            place.0,
            place.1,
            format!("{what} sums to {sum} (must be 1 within {ROW_TOLERANCE}){whence}"),
        ));
    }
    Ok(())
}

/// Rescale a sparse row (positive entries, in index order) that sums to one within the tolerance so
/// that its sum in index order is exactly 1.0.
///
/// Dividing by the sum alone leaves a sum within a few ulps of one, which [`FiniteModel::from_parts`]
/// would divide by again; when that happens the last entry takes the remainder
/// `1 - (sum of the entries before it)`. For a prefix sum `a` in [0, 1], `fl(a + fl(1 - a)) = 1`
/// exactly (the rounding error of `1 - a` is at most 2^-54, half the spacing below 1), so the
/// resulting row is a fixed point: reading a written model gives back the very same numbers.
fn make_exact(row: &mut [(usize, f64)]) {
    let sum = sequential_sum(row);
    if sum == 1.0 || sum <= 0.0 {
        return;
    }
    for e in row.iter_mut() {
        e.1 /= sum;
    }
    if sequential_sum(row) == 1.0 {
        return;
    }
    if let Some(k) = row.iter().rposition(|e| e.1 > 0.0) {
        let last = 1.0 - sequential_sum(&row[..k]);
        if last > 0.0 {
            row[k].1 = last;
        }
    }
}

/// [`make_exact`] for a dense row (the start distribution); zeros change no sum.
fn make_exact_dense(row: &mut [f64]) {
    let mut sparse: Vec<(usize, f64)> = row.iter().copied().enumerate().filter(|e| e.1 > 0.0).collect();
    make_exact(&mut sparse);
    for (j, p) in sparse {
        row[j] = p;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(values: &[f64]) -> Vec<(usize, f64)> {
        values.iter().copied().enumerate().collect()
    }

    #[test]
    fn make_exact_gives_rows_summing_to_one_exactly() {
        let mut row = entries(&[0.1, 0.2, 0.3, 0.4 + 3e-7]);
        make_exact(&mut row);
        assert_eq!(sequential_sum(&row), 1.0);
        let before = row.clone();
        make_exact(&mut row);
        assert_eq!(row, before, "a fixed point");
        let mut thirds = entries(&[1.0 / 3.0; 3]);
        make_exact(&mut thirds);
        assert_eq!(sequential_sum(&thirds), 1.0);
        let mut sevenths = entries(&[1.0 / 7.0; 7]);
        make_exact(&mut sevenths);
        assert_eq!(sequential_sum(&sevenths), 1.0);
    }

    fn nonzeros(row: &ProbRow, n: usize, b0: &[(usize, f64)]) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        row.for_each_nonzero(n, b0, |j, p| out.push((j, p)));
        assert_eq!(out.len(), row.nonzeros(n, b0), "the count agrees with the entries");
        out
    }

    #[test]
    fn rows_keep_a_base_and_overrides() {
        let mut row = ProbRow::UNSET;
        assert_eq!(row.set_all(Base::Const(0.25)), 0);
        assert_eq!(row.set_one(2, 0.0), 1);
        assert_eq!(row.set_one(2, 0.5), 0, "an overwrite holds nothing more");
        assert_eq!(row.set_one(0, 0.0), 1, "out of order inserts stay sorted");
        assert_eq!(nonzeros(&row, 4, &[]), vec![(1, 0.25), (2, 0.5), (3, 0.25)]);
        let b0 = [(1, 0.5), (3, 0.5)];
        assert_eq!(row.set_all(Base::Start), -2);
        row.set_one(3, 0.0);
        row.set_one(0, 0.5);
        assert_eq!(nonzeros(&row, 4, &b0), vec![(0, 0.5), (1, 0.5)]);
        row.set_sparse(vec![(3, 1.0)]);
        assert_eq!(nonzeros(&row, 4, &b0), vec![(3, 1.0)]);
        let mut fresh = ProbRow::UNSET;
        fresh.set_one(1, 1.0);
        assert_eq!(fresh.base, Base::Const(0.0), "a single entry starts a row of zeros");
    }

    #[test]
    fn reward_blocks_expand_and_count_cells() {
        let mut t = Tables::new(2, 1, 3, 100);
        assert_eq!(t.held, 0);
        t.r_single([Sel::All, Sel::One(0), Sel::One(1), Sel::One(2)], 5.0, (1, 1)).unwrap();
        // Block (0, 0) now holds row 1 (1 cell) with one observation overridden (1 cell).
        assert_eq!(t.held, 2);
        assert_eq!(t.r[0].row(1).get(2), 5.0);
        assert_eq!(t.r[0].row(1).get(1), 0.0);
        assert_eq!(t.r[0].row(0).get(2), 0.0);
        // A wildcard over next states sets the observation in every row, the base included.
        t.r_single([Sel::All, Sel::One(0), Sel::All, Sel::One(0)], 7.0, (1, 1)).unwrap();
        assert_eq!((t.r[0].row(0).get(0), t.r[0].row(1).get(0), t.r[0].row(1).get(2)), (7.0, 7.0, 5.0));
        t.r_single([Sel::All, Sel::All, Sel::All, Sel::All], 1.0, (2, 1)).unwrap();
        assert_eq!(t.held, 0);
        let mut small = Tables::new(2, 1, 3, 1);
        let e = small.r_single([Sel::All, Sel::One(0), Sel::One(1), Sel::One(2)], 5.0, (4, 9)).unwrap_err();
        assert!(
            matches!(&e, Error::Parse { line: 4, column: 9, message, .. } if message.contains("max_nonzeros")),
            "{e}"
        );
    }
}
