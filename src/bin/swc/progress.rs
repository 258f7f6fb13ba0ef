//! The progress display of `swc synth` and `swc verify` on a terminal.

use std::io::IsTerminal;

/// A spinner per stage on stderr, shown only on a terminal and only once a stage has run for a
/// second (short runs print nothing).
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    terminal: bool,
    /// What the stages count (rows, points, states), read by the display thread.
    pub meter: std::sync::Arc<swc::progress::Meter>,
}

impl Progress {
    pub fn new() -> Progress {
        Progress {
            bar: None,
            terminal: std::io::stderr().is_terminal(),
            meter: Default::default(),
        }
    }

    /// A new stage: after a second (so that short runs print nothing), a bar with counts and
    /// an ETA while the stage's current phase has a known total, else a spinner with the count.
    pub fn stage(&mut self, name: &'static str) {
        self.finish();
        self.meter.start("", 0);
        if !self.terminal {
            return;
        }
        let bar = indicatif::ProgressBar::hidden();
        let spinner =
            indicatif::ProgressStyle::with_template("{spinner} {msg} {human_pos} ({elapsed})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner());
        let counted = indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {human_pos}/{human_len} {prefix}",
        )
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
        bar.set_style(spinner.clone());
        bar.set_message(name);
        // Reveal the bar after a second, from a timer thread that then follows the meter until
        // the bar is finished (a finished bar stays hidden).
        let shown = bar.clone();
        let meter = self.meter.clone();
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs(1));
            if shown.is_finished() {
                return;
            }
            shown.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            shown.enable_steady_tick(std::time::Duration::from_millis(120));
            let mut last = ("", u64::MAX);
            // The phase's first sight (time, count): the ETA is the rate since then, extended
            // to the total (indicatif's own estimate lags when counts arrive in large chunks).
            let mut seen = (std::time::Instant::now(), 0u64);
            while !shown.is_finished() {
                let (phase, done, total) = meter.read();
                if (phase, total) != last {
                    last = (phase, total);
                    seen = (std::time::Instant::now(), done);
                    shown.reset();
                    shown.set_style(if total > 0 {
                        counted.clone()
                    } else {
                        spinner.clone()
                    });
                    shown.set_length(total);
                    shown.set_message(if phase.is_empty() {
                        name.to_string()
                    } else {
                        format!("{name} ({phase})")
                    });
                }
                shown.set_position(done);
                if total > 0 {
                    let secs = seen.0.elapsed().as_secs_f64();
                    let rate = (done.saturating_sub(seen.1)) as f64 / secs.max(1e-3);
                    shown.set_prefix(if rate > 0.0 && secs >= 0.5 {
                        let left = (total.saturating_sub(done)) as f64 / rate;
                        format!("({:.0} s, about {:.0} s left)", secs, left.ceil())
                    } else {
                        format!("({:.0} s)", secs)
                    });
                }
                std::thread::sleep(std::time::Duration::from_millis(200));
            }
        });
        self.bar = Some(bar);
    }

    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}
