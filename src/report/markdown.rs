//! The rows as Markdown tables.

use crate::report::Row;

/// The rows as Markdown tables, one per experiment and scene.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::new();
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows {
        let k = (r.experiment.clone(), r.scene.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    for (experiment, scene) in keys {
        out.push_str(&format!("\n### {experiment}, {scene}\n\n"));
        let group: Vec<&Row> = rows.iter().filter(|r| r.experiment == experiment && r.scene == scene).collect();
        let resources: Vec<String> = group[0].remaining.keys().cloned().collect();
        let sensors: Vec<String> = group[0].observations.keys().cloned().collect();
        out.push_str("| method | accuracy (%) | ");
        for r in &resources {
            out.push_str(&format!("remaining {r} | "));
        }
        for s in &sensors {
            out.push_str(&format!("#obs {s} | "));
        }
        out.push_str("steps | depleted (%) | solve (s) | L(b0), U(b0) | vs best greedy (paired, points) |\n|---|---|");
        for _ in 0..resources.len() + sensors.len() + 5 {
            out.push_str("---|");
        }
        out.push('\n');
        for r in group {
            out.push_str(&format!("| {} | {:.1} ± {:.1} | ", r.method, 100.0 * r.accuracy, 100.0 * r.accuracy_ci95));
            for k in &resources {
                out.push_str(&format!("{:.2} | ", r.remaining[k]));
            }
            for k in &sensors {
                out.push_str(&format!("{:.2} | ", r.observations[k]));
            }
            let solve = r.solve_s.map_or("-".to_string(), |s| format!("{s:.1}"));
            let bounds = match (r.lower_bound, r.upper_bound) {
                (Some(l), Some(u)) => format!("{l:.2}, {u:.2}"),
                _ => "-".to_string(),
            };
            let paired = r.vs_best_greedy.as_ref().map_or("-".to_string(), |p| {
                format!(
                    "{:+.1} ± {:.1} vs {} ({}/{})",
                    100.0 * p.difference,
                    100.0 * p.ci95,
                    p.against,
                    p.wins,
                    p.losses
                )
            });
            out.push_str(&format!("{:.1} | {:.1} | {solve} | {bounds} | {paired} |\n", r.steps, 100.0 * r.depleted));
        }
    }
    out
}
