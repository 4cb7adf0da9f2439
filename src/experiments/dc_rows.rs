//! Rows of the POMDP-DC tables that need no solve: static selections, Infor, tallies and paired
//! comparisons.

use super::*;
use crate::Result;
use crate::common::*;
use crate::dc::{DcOutcome, DcSystem};
use crate::experiments::Run;
use crate::report::Row;
use discriminative::argmax;

pub(crate) struct Tally {
    pub(crate) correct: Vec<bool>,
    pub(crate) channels: f64,
    pub(crate) remaining: f64,
    pub(crate) steps: f64,
    pub(crate) depleted: f64,
}

impl Tally {
    pub(crate) fn fixed(correct: Vec<bool>, channels: usize, budget: u64) -> Self {
        Tally {
            correct,
            channels: channels as f64,
            remaining: budget as f64 - channels as f64,
            steps: channels as f64 + 1.0,
            depleted: 0.0,
        }
    }

    pub(crate) fn of(outcomes: &[DcOutcome]) -> Self {
        let n = outcomes.len().max(1) as f64;
        Tally {
            correct: outcomes.iter().map(|o| o.correct).collect(),
            channels: outcomes.iter().map(|o| o.channels as f64).sum::<f64>() / n,
            remaining: outcomes.iter().map(|o| o.remaining).sum::<f64>() / n,
            steps: outcomes.iter().map(|o| o.steps as f64).sum::<f64>() / n,
            depleted: outcomes.iter().filter(|o| o.depleted).count() as f64 / n,
        }
    }

    pub(crate) fn row(&self, experiment: &str, scene: &str, method: &str, solve_s: Option<f64>, note: String) -> Row {
        let n = self.correct.len().max(1) as f64;
        let acc = accuracy(&self.correct);
        Row {
            experiment: experiment.into(),
            scene: scene.into(),
            method: method.into(),
            accuracy: acc,
            accuracy_ci95: 1.96 * (acc * (1.0 - acc) / n).sqrt(),
            remaining: [("observations".to_string(), self.remaining)].into_iter().collect(),
            observations: [("views".to_string(), self.channels)].into_iter().collect(),
            steps: self.steps,
            depleted: self.depleted,
            episodes: self.correct.len(),
            solve_s,
            lower_bound: None,
            upper_bound: None,
            vs_best_greedy: None,
            note: Some(note),
        }
    }
}

pub(crate) fn names(sys: &DcSystem, ks: &[usize]) -> String {
    ks.iter().map(|&k| sys.channels()[k].name.clone()).collect::<Vec<_>>().join(" + ")
}

/// "single view average": the mean over channels of the single-channel test accuracy.
pub(crate) fn single_average_row(
    sys: &DcSystem,
    d: &DcData,
    experiment: &str,
    method: &str,
    classifier: &str,
) -> Result<Row> {
    let acc = single_accuracies(sys, d, &d.test)?;
    let mean = acc.iter().sum::<f64>() / acc.len() as f64;
    let per: Vec<String> = acc.iter().map(|a| format!("{:.1}", 100.0 * a)).collect();
    let n = (d.test.len() * acc.len()) as f64;
    let mut row = Tally::fixed(Vec::new(), 1, 1).row(
        experiment,
        &d.name,
        method,
        None,
        format!("{classifier}; mean of the single-view accuracies [{}] %", per.join(", ")),
    );
    row.accuracy = mean;
    row.accuracy_ci95 = 1.96 * (mean * (1.0 - mean) / n).sqrt();
    row.episodes = d.test.len() * acc.len();
    Ok(row)
}

pub(crate) fn static_row(
    sys: &DcSystem,
    d: &DcData,
    experiment: &str,
    method: &str,
    classifier: &str,
    n: usize,
) -> Result<Row> {
    let best = best_channels(sys, d, n)?;
    let correct = static_correct(sys, d, &d.test, &best)?;
    Ok(Tally::fixed(correct, n, n as u64).row(
        experiment,
        &d.name,
        method,
        None,
        format!("{classifier}; views {} (best single-view accuracy on training instances)", names(sys, &best)),
    ))
}

/// The per-instance outcomes of the rows of one table, for paired comparisons.
#[derive(Default)]
pub(crate) struct Paired(Vec<(String, Vec<bool>)>);

impl Paired {
    pub(crate) fn record(&mut self, method: &str, correct: Vec<bool>) {
        self.0.push((method.to_string(), correct));
    }

    pub(crate) fn get(&self, method: &str) -> Option<&[bool]> {
        self.0.iter().find(|e| e.0 == method).map(|e| e.1.as_slice())
    }

    /// Set row `method`'s [`Row::vs_best_greedy`]: its paired difference against whichever of
    /// `greedy` (rows recorded here) is the most accurate on the test instances.
    pub(crate) fn pair_with_best(&self, rows: &mut [Row], method: &str, greedy: &[&str]) {
        let Some(a) = self.get(method) else { return };
        let best = greedy.iter().filter_map(|&g| self.get(g).filter(|b| b.len() == a.len()).map(|b| (g, b))).fold(
            None,
            |best: Option<(&str, &[bool])>, (g, b)| match best {
                Some((_, x)) if accuracy(x) >= accuracy(b) => best,
                _ => Some((g, b)),
            },
        );
        if let (Some((name, b)), Some(row)) = (best, rows.iter_mut().find(|r| r.method == method)) {
            row.vs_best_greedy = Some(crate::report::Paired::of(a, b, name));
        }
    }

    /// Append to the note of row `method` its paired differences against each of `others` on the
    /// same test instances: the difference of accuracies with a 95% interval of the paired mean
    /// (instance `i` scores +1 if only `method` recognises it, -1 if only the other does), and the
    /// two discordant counts.
    pub(crate) fn annotate(&self, rows: &mut [Row], method: &str, others: &[&str]) {
        let Some(a) = self.get(method) else { return };
        let parts: Vec<String> = others
            .iter()
            .filter_map(|&o| self.get(o).filter(|b| b.len() == a.len()).map(|b| (o, paired_difference(a, b))))
            .map(|(o, (d, ci, wins, losses))| {
                format!("{:+.1} ± {:.1} points against {o} ({wins} instances only this row recognises, {losses} only that one)", 100.0 * d, 100.0 * ci)
            })
            .collect();
        if parts.is_empty() {
            return;
        }
        if let Some(row) = rows.iter_mut().find(|r| r.method == method) {
            let note = row.note.get_or_insert_with(String::new);
            note.push_str(&format!("; paired on the same {} test instances: {}", a.len(), parts.join(", ")));
        }
    }
}

/// Infor \[5\]: greedily read the channel of largest expected information gain under the naive-Bayes
/// posterior (its scores are log-likelihoods), `budget` channels, then recognise by eq. (7).
pub(crate) fn infor_row(sys: &DcSystem, d: &DcData, experiment: &str, budget: usize, run: &Run) -> Result<Row> {
    let nc = sys.n_classes();
    let nk = sys.channels().len();
    // Per channel and class: the scores of up to 15 training vectors (deterministic choice).
    let per_class = 15;
    let mut r = crate::common::stream(run.seed(), Stream::DcRows(90));
    let pool = d.data.assemble_instances(&d.train, per_class * nc, &mut r)?;
    let mut sample_scores = vec![vec![Vec::new(); nc]; nk];
    for inst in &pool {
        for (k, by_class) in sample_scores.iter_mut().enumerate() {
            if by_class[inst.class].len() < per_class {
                let s = sys.scorer(k).score_vec(&read(sys, d, inst, k))?;
                by_class[inst.class].push(s);
            }
        }
    }
    let mut correct = Vec::with_capacity(d.test.len());
    let mut post = vec![0.0; nc];
    let mut tmp_log = vec![0.0; nc];
    let mut tmp = vec![0.0; nc];
    for inst in &d.test {
        let mut log = vec![0.0; nc];
        let mut read_set: Vec<usize> = Vec::new();
        for _ in 0..budget.min(nk) {
            softmax_into(&log, &mut post);
            let h0 = entropy(&post);
            let mut best = (f64::NEG_INFINITY, 0);
            for k in (0..nk).filter(|k| !read_set.contains(k)) {
                let mut expected = 0.0;
                for (c, samples) in sample_scores[k].iter().enumerate() {
                    if post[c] <= 0.0 || samples.is_empty() {
                        continue;
                    }
                    let mut h = 0.0;
                    for s in samples {
                        tmp_log.iter_mut().zip(log.iter().zip(s)).for_each(|(t, (a, b))| *t = a + b);
                        softmax_into(&tmp_log, &mut tmp);
                        h += entropy(&tmp);
                    }
                    expected += post[c] * h / samples.len() as f64;
                }
                let gain = h0 - expected;
                if gain > best.0 {
                    best = (gain, k);
                }
            }
            let k = best.1;
            let s = sys.scorer(k).score_vec(&read(sys, d, inst, k))?;
            log.iter_mut().zip(&s).for_each(|(a, b)| *a += b);
            read_set.push(k);
        }
        correct.push(argmax(&log) == inst.class);
    }
    Ok(Tally::fixed(correct, budget.min(nk), budget as u64).row(
        experiment,
        &d.name,
        "Infor",
        None,
        "naive Bayes; greedy expected information gain, Monte Carlo over 15 training vectors per class".into(),
    ))
}
