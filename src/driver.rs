//! Sequences the stages: source bytes → AST → model → certified system. Used by the CLI and by
//! the tests, so both exercise exactly the same path. Reads input; writes nothing.

use crate::certify::{self, Certified};
use crate::diag::{Error, Span};
use crate::model::{self, System};
use crate::syntax::{self, ast};

/// A spec's text as given, decoded.
#[derive(Clone, Debug)]
pub struct Source {
    pub name: String,
    pub text: String,
}

/// Decodes spec bytes; invalid UTF-8 is an error pointing at the first bad byte.
pub fn decode(name: &str, bytes: &[u8]) -> Result<Source, (Source, Vec<Error>)> {
    match std::str::from_utf8(bytes) {
        Ok(t) => Ok(Source {
            name: name.to_string(),
            text: t.to_string(),
        }),
        Err(e) => {
            let at = e.valid_up_to();
            let lossy = Source {
                name: name.to_string(),
                text: String::from_utf8_lossy(bytes).into_owned(),
            };
            // The lossy text has the same prefix, so the offset is valid in it.
            Err((
                lossy,
                vec![Error::NotUtf8 {
                    at: Span::new(at, at + 1),
                }],
            ))
        }
    }
}

/// Stage 1.
pub fn parse(src: &str) -> Result<ast::Spec, Vec<Error>> {
    syntax::parse(src).map_err(|e| vec![e])
}

/// Stages 1–2.
pub fn lower(src: &str) -> Result<System, Vec<Error>> {
    model::lower(&parse(src)?)
}

/// Stages 1–3: everything `swc check` does.
pub fn check(src: &str) -> Result<Certified, Vec<Error>> {
    certify::check(lower(src)?)
}

/// Runs `f` on a thread with a large stack: the recursive stages are bounded by
/// [`syntax::MAX_DEPTH`], and this makes that bound comfortably safe.
pub fn with_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(f)
        .expect("spawning the worker thread")
        .join()
        .unwrap_or_else(|p| std::panic::resume_unwind(p))
}

/// 1-based line and column of a byte offset.
pub fn line_col(text: &str, offset: u32) -> (usize, usize) {
    let offset = (offset as usize).min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let col = String::from_utf8_lossy(&before[start..]).chars().count() + 1;
    (line, col)
}
