//! The Markdown section of the `torres2018` findings profile: for each
//! slice of the grid, the eight findings of Torres, Nakajima & Godage
//! (2018) with their verdicts and numbers, then the criteria.

use super::bootstrap::{percent, Confidence};
use super::calibration::{by_slice, overview};
use super::{Finding, Verdict};
use crate::report::aggregate::Table;
use crate::report::markdown::cell;
use std::fmt::Write;

/// The section's text; with `conf`, each verdict carries its bootstrap share.
pub fn section(t: &Table, conf: Option<&Confidence>) -> String {
    let mut s = String::new();
    write(&mut s, t, conf);
    s
}

fn write(s: &mut String, t: &Table, conf: Option<&Confidence>) {
    let _ = writeln!(s, "\n## The paper's findings\n");
    let _ = writeln!(
        s,
        "Torres, Nakajima & Godage (2018), checked on this run's means over successful trials (points whose trials all failed are left out). Findings 1–4 are decided on the paper's NMSE (NMSE_paper = Σ(y−ŷ)²/Σy², y the target and ŷ the readout; the paper writes the target as ŷ) and, as a second opinion, on NMSE_var; 5–8 on the capacities."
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
    let mut criteria: Vec<(u8, &'static str)> = Vec::new();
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
        let _ = writeln!(
            s,
            "| # | finding | verdict | numbers | NMSE_var verdict | NMSE_var numbers |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for f in found {
            let share = conf.and_then(|c| c.of(&slice.label, f.id));
            row(s, f, share);
            if !criteria.iter().any(|(id, _)| *id == f.id) {
                criteria.push((f.id, f.criterion));
            }
        }
    }
    let _ = writeln!(s, "\nCriteria:\n");
    for (id, c) in criteria {
        let _ = writeln!(s, "{id}. {c}");
    }
}

fn row(s: &mut String, f: &Finding, share: Option<f64>) {
    let verdict = match share.filter(|_| f.check.verdict != Verdict::NotTestable) {
        Some(p) => format!("**{}** ({})", f.check.verdict.text(), percent(p)),
        None => format!("**{}**", f.check.verdict.text()),
    };
    let (vv, ve) = match &f.var_check {
        Some(c) => (c.verdict.text().to_string(), cell(&c.evidence)),
        None => ("—".to_string(), "—".to_string()),
    };
    let _ = writeln!(
        s,
        "| {} | {} | {} | {} | {} | {} |",
        f.id,
        cell(f.claim),
        verdict,
        cell(&f.check.evidence),
        vv,
        ve
    );
}
