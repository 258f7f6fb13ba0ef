//! Stage 6, emit: every artifact format; only emit writes artifacts (atomically).

pub mod bin;
