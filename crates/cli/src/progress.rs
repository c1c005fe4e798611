//! Progress bars (indicatif) for the workflows' solves, and the accuracy mode's notes on stderr.

use indicatif::{ProgressBar, ProgressStyle};
use mamma_mechanics::SolverEvent;
use mamma_workflow::{Progress, SolveObserver};

/// Positions of a bar: the load factor in thousandths.
const BAR_LENGTH: u64 = 1000;

/// Load factors this close to 1 count as the full load.
const FULL_LOAD: f64 = 1.0 - 1e-12;

/// A progress bar per solve (or nothing when quiet).
pub struct Bars {
    /// No bars, no notes.
    pub quiet: bool,
}

impl Progress for Bars {
    fn solve(&self, label: &str) -> SolveObserver {
        if self.quiet {
            return Box::new(|_| {});
        }
        let bar = ProgressBar::new(BAR_LENGTH);
        bar.set_style(
            ProgressStyle::with_template("{prefix:>10} [{bar:30}] {percent:>3}% {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        Box::new(move |ev| show(&bar, ev))
    }

    fn note(&self, line: &str) {
        if !self.quiet {
            eprintln!("{line}");
        }
    }
}

fn show(bar: &ProgressBar, ev: &SolverEvent<'_>) {
    match ev {
        SolverEvent::StepStarted { step, load_factor } => {
            bar.set_message(format!("step {step} -> {load_factor:.3}"));
        }
        SolverEvent::Iteration(r) => {
            bar.set_message(format!(
                "step {} it {} |R_u| {:.2e} N",
                r.step, r.iteration, r.residual_displacement
            ));
        }
        SolverEvent::StepConverged(s) => {
            bar.set_position((s.load_factor * BAR_LENGTH as f64) as u64);
            if s.load_factor >= FULL_LOAD {
                bar.finish_with_message(format!("converged in {} steps", s.step));
            }
        }
        SolverEvent::CutBack { load_factor, .. } => {
            bar.set_message(format!("cut back at {load_factor:.3}"));
        }
        SolverEvent::Augmented { pass, .. } => {
            bar.set_message(format!(
                "augmented: penetration {:.2e} m",
                pass.worst_penetration
            ));
        }
    }
}
