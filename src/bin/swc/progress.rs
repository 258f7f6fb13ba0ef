//! The progress display of `swc synth` and `swc verify`: a bar on a terminal, lines otherwise.

use std::io::IsTerminal;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A spinner or bar per stage on stderr on a terminal, once a stage has run for a second
/// (short runs print nothing). When stderr is not a terminal (a log, a CI job), a stage that
/// runs longer than [`LINE_AFTER`] gets a line when it has, one every [`LINE_EVERY`] with its
/// counts, and one when it ends: a long `verify` in a batch job says where it is.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    /// The line-printing thread and its stop flag, while a stage runs off a terminal.
    lines: Option<(Arc<AtomicBool>, std::thread::JoinHandle<()>)>,
    terminal: bool,
    /// What the stages count (rows, points, states), read by the display thread.
    pub meter: std::sync::Arc<swc::progress::Meter>,
}

impl Progress {
    pub fn new() -> Progress {
        Progress {
            bar: None,
            lines: None,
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
            self.lines = Some(lines(name, self.meter.clone()));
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
        // The thread prints its last line (if it printed any) before anything after the stage.
        if let Some((stop, thread)) = self.lines.take() {
            stop.store(true, Ordering::SeqCst);
            thread.thread().unpark();
            let _ = thread.join();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Off a terminal: the first line after this long in a stage.
const LINE_AFTER: std::time::Duration = std::time::Duration::from_secs(2);
/// Off a terminal: then a line this often.
const LINE_EVERY: std::time::Duration = std::time::Duration::from_secs(30);

/// The stage's counts as a line: `swc: verify (lattice points) 120 000/6 860 000 (32 s, about
/// 1 790 s left)`.
fn line(name: &str, meter: &swc::progress::Meter, since: std::time::Instant) -> String {
    let (phase, done, total) = meter.read();
    let secs = since.elapsed().as_secs_f64();
    let what = if phase.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({phase})")
    };
    let count = swc::report::count(done as u128);
    if total > 0 && done > 0 {
        let left = (total.saturating_sub(done)) as f64 * secs / done as f64;
        format!(
            "swc: {what} {count}/{} ({secs:.0} s, about {:.0} s left)",
            swc::report::count(total as u128),
            left.ceil()
        )
    } else if done > 0 {
        format!("swc: {what} {count} ({secs:.0} s)")
    } else {
        format!("swc: {what} ({secs:.0} s)")
    }
}

/// Starts the line printer of one stage; it stops (with a last line, if it printed any) when
/// the returned flag is set and the thread unparked.
fn lines(
    name: &'static str,
    meter: Arc<swc::progress::Meter>,
) -> (Arc<AtomicBool>, std::thread::JoinHandle<()>) {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let thread = std::thread::spawn(move || {
        let start = std::time::Instant::now();
        let mut next = LINE_AFTER;
        let mut printed = false;
        loop {
            // Woken by `finish` at once, else at the next line's time (or spuriously).
            std::thread::park_timeout(next.saturating_sub(start.elapsed()));
            if flag.load(Ordering::SeqCst) {
                if printed {
                    eprintln!("swc: {name} done ({:.0} s)", start.elapsed().as_secs_f64());
                }
                return;
            }
            if start.elapsed() >= next {
                eprintln!("{}", line(name, &meter, start));
                printed = true;
                next += LINE_EVERY;
            }
        }
    });
    (stop, thread)
}
