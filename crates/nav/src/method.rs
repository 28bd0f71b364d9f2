//! The methods the navigator runs (`oon_core::method`), and how each verifies.

pub use oon_core::method::{Method, UnknownMethod};

use crate::verify::Verification;

/// How `method` verifies what it sees: the paper's combined score, or one of its parts.
pub(crate) fn verification_of(method: Method) -> Verification {
    match method {
        Method::OursText => Verification::TextOnly,
        Method::OursLlm => Verification::ImageOnly,
        _ => Verification::Combined,
    }
}
