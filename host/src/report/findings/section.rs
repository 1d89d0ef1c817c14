//! The Markdown section of the `torres2018` findings profile: for each
//! slice of the grid, the eight findings of Torres, Nakajima & Godage
//! (2018) with their verdicts and numbers, then the criteria.

use super::bootstrap::{percent, Confidence};
use super::calibration::{by_slice, overview};
use super::{robustness, Verdict};
use crate::report::aggregate::Table;
use crate::report::markdown::cell;
use std::fmt::Write;

/// The section's text; with `conf`, each verdict carries its bootstrap
/// share; with `variants`, the robustness table over them.
pub fn section(t: &Table, conf: Option<&Confidence>, variants: &robustness::Variants) -> String {
    let mut s = String::new();
    write(&mut s, t, conf);
    robustness::write(&mut s, t, variants);
    s
}

fn write(s: &mut String, t: &Table, conf: Option<&Confidence>) {
    let _ = writeln!(s, "\n## The paper's findings\n");
    let _ = writeln!(
        s,
        "Torres, Nakajima & Godage (2018), checked on this run's means over successful trials (points whose trials all failed are left out). Findings 1–4 are decided on the paper's NMSE (NMSE_paper = Σ(y−ŷ)²/Σy², y the target and ŷ the readout; the paper writes the target as ŷ), 5–8 on the capacities. Where the paper's words read two ways (findings 3 and 6) the second reading is the row below, labelled, and is not counted."
    );
    if let Some(c) = conf {
        let _ = writeln!(
            s,
            "\nThe percentage beside a verdict is how often the finding holds over {} bootstrap resamples of the trials (each point's trials drawn with replacement, a fixed seed): near 100 % or 0 % the verdict is firm, near 50 % it rests on a margin smaller than the trial-to-trial spread.",
            c.resamples
        );
    }
    let slices = by_slice(t);
    if slices.len() > 1 {
        overview(s, &slices, conf);
    }
    let mut criteria: Vec<(String, &'static str)> = Vec::new();
    for slice in &slices {
        let found = &slice.found;
        if !slice.label.is_empty() {
            let _ = writeln!(s, "\n### {}", slice.label);
        }
        let count = |v: Verdict| found.iter().filter(|f| f.check.verdict == v).count();
        let _ = writeln!(
            s,
            "\n{} reproduced, {} not reproduced, {} not testable.\n",
            count(Verdict::Reproduced),
            count(Verdict::NotReproduced),
            count(Verdict::NotTestable)
        );
        let _ = writeln!(s, "| # | finding | verdict | numbers |");
        let _ = writeln!(s, "|---|---|---|---|");
        for f in found {
            let share = conf.and_then(|c| c.of(&slice.label, f.id));
            row(s, &f.id.to_string(), f.claim, &f.check, share, true);
            if !criteria.iter().any(|(id, _)| *id == f.id.to_string()) {
                criteria.push((f.id.to_string(), f.criterion));
            }
            if let Some(alt) = &f.alt {
                let share = conf.and_then(|c| c.of_alt(&slice.label, f.id));
                let id = format!("{} ({})", f.id, alt.label);
                let claim = format!("{} reading, not counted", alt.label);
                row(s, &id, &claim, &alt.check, share, false);
                if !criteria.iter().any(|(i, _)| *i == id) {
                    criteria.push((id, alt.criterion));
                }
            }
        }
    }
    let _ = writeln!(s, "\nCriteria:\n");
    for (id, c) in criteria {
        let _ = writeln!(s, "- {id}: {c}");
    }
}

fn row(s: &mut String, id: &str, claim: &str, c: &super::Check, share: Option<f64>, bold: bool) {
    let text = if bold {
        format!("**{}**", c.verdict.text())
    } else {
        c.verdict.text().to_string()
    };
    let verdict = match share.filter(|_| c.verdict != Verdict::NotTestable) {
        Some(p) => format!("{text} ({})", percent(p)),
        None => text,
    };
    let _ = writeln!(
        s,
        "| {id} | {} | {verdict} | {} |",
        cell(claim),
        cell(&c.evidence)
    );
}
