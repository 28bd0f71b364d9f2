//! Declaring a configuration section once: each field's name, type, default, allowed range,
//! doc and paper symbol in one place ([`section!`]), from which the struct, its `Default`, its
//! range checks and the reference in `docs/configuration.md` ([`crate::reference`]) are made.

use std::fmt;

/// What values a field accepts, beyond its type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    /// Any value of the type.
    Any,
    /// A finite number between two bounds, each open or closed.
    Range {
        /// The lower bound.
        lo: f64,
        /// Whether the lower bound itself is excluded.
        lo_open: bool,
        /// The upper bound (infinite: none).
        hi: f64,
        /// Whether the upper bound itself is excluded.
        hi_open: bool,
    },
    /// One of these words.
    OneOf(&'static [&'static str]),
    /// A list with at least one element.
    NonEmpty,
}

/// Any value of the type.
pub const fn any() -> Check {
    Check::Any
}

/// A finite number above 0.
pub const fn positive() -> Check {
    Check::Range {
        lo: 0.0,
        lo_open: true,
        hi: f64::INFINITY,
        hi_open: false,
    }
}

/// A finite number, 0 or above.
pub const fn non_negative() -> Check {
    at_least(0.0)
}

/// A finite number, `lo` or above.
pub const fn at_least(lo: f64) -> Check {
    Check::Range {
        lo,
        lo_open: false,
        hi: f64::INFINITY,
        hi_open: false,
    }
}

/// A number in `[0, 1]`: a probability or a share.
pub const fn unit() -> Check {
    closed(0.0, 1.0)
}

/// A number in `[lo, hi]`.
pub const fn closed(lo: f64, hi: f64) -> Check {
    Check::Range {
        lo,
        lo_open: false,
        hi,
        hi_open: false,
    }
}

/// A number in `(lo, hi)`.
pub const fn open(lo: f64, hi: f64) -> Check {
    Check::Range {
        lo,
        lo_open: true,
        hi,
        hi_open: true,
    }
}

/// A number in `[lo, hi)`.
pub const fn below(lo: f64, hi: f64) -> Check {
    Check::Range {
        lo,
        lo_open: false,
        hi,
        hi_open: true,
    }
}

/// A number in `(lo, hi]`.
pub const fn above(lo: f64, hi: f64) -> Check {
    Check::Range {
        lo,
        lo_open: true,
        hi,
        hi_open: false,
    }
}

/// One of these words.
pub const fn one_of(words: &'static [&'static str]) -> Check {
    Check::OneOf(words)
}

/// A list with at least one element.
pub const fn non_empty() -> Check {
    Check::NonEmpty
}

impl fmt::Display for Check {
    /// The range as the reference shows it: `> 0`, `[0, 1]`, `` `a`, `b` or `c` ``; empty for
    /// [`Check::Any`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Check::Any => Ok(()),
            Check::Range {
                lo,
                lo_open,
                hi,
                hi_open,
            } => {
                if hi.is_infinite() {
                    write!(f, "{} {lo}", if lo_open { ">" } else { "≥" })
                } else {
                    let (l, r) = (
                        if lo_open { '(' } else { '[' },
                        if hi_open { ')' } else { ']' },
                    );
                    write!(f, "{l}{lo}, {hi}{r}")
                }
            }
            Check::OneOf(words) => {
                for (i, w) in words.iter().enumerate() {
                    let sep = match i {
                        0 => "",
                        _ if i + 1 == words.len() => " or ",
                        _ => ", ",
                    };
                    write!(f, "{sep}`{w}`")?;
                }
                Ok(())
            }
            Check::NonEmpty => f.write_str("not empty"),
        }
    }
}

impl Check {
    fn number(&self, v: f64) -> Result<(), String> {
        match *self {
            Check::Range {
                lo,
                lo_open,
                hi,
                hi_open,
            } => {
                let above_lo = if lo_open { v > lo } else { v >= lo };
                let below_hi = if hi_open { v < hi } else { v <= hi };
                if v.is_finite() && above_lo && below_hi {
                    Ok(())
                } else if hi.is_infinite() {
                    Err(format!("must be {self}, got {v}"))
                } else {
                    Err(format!("must be in {self}, got {v}"))
                }
            }
            _ => Ok(()),
        }
    }
}

/// A type a config field may have: what the reference calls it and how a [`Check`] applies.
pub trait Value {
    /// The type's name in the reference (`number`, `integer`, `string`, …).
    const KIND: &'static str;
    /// `Ok` when the value passes `check`, else why not.
    fn check(&self, check: &Check) -> Result<(), String>;
}

macro_rules! number_value {
    ($kind:literal: $($t:ty),*) => {$(
        impl Value for $t {
            const KIND: &'static str = $kind;
            fn check(&self, check: &Check) -> Result<(), String> {
                // Every config integer and float fits an f64 closely enough to range-check.
                #[allow(clippy::cast_precision_loss, clippy::cast_lossless)]
                check.number(*self as f64)
            }
        }
    )*};
}
number_value!("number": f32, f64);
number_value!("integer": usize, u32, u64);

impl Value for bool {
    const KIND: &'static str = "bool";
    fn check(&self, _: &Check) -> Result<(), String> {
        Ok(())
    }
}

impl Value for String {
    const KIND: &'static str = "string";
    fn check(&self, check: &Check) -> Result<(), String> {
        match check {
            Check::OneOf(words) if !words.contains(&self.as_str()) => {
                Err(format!("must be {check}, got {self:?}"))
            }
            _ => Ok(()),
        }
    }
}

impl<T> Value for Vec<T> {
    const KIND: &'static str = "list";
    fn check(&self, check: &Check) -> Result<(), String> {
        match check {
            Check::NonEmpty if self.is_empty() => Err("must not be empty".to_owned()),
            _ => Ok(()),
        }
    }
}

impl Value for [f32; 3] {
    const KIND: &'static str = "3 numbers";
    fn check(&self, _: &Check) -> Result<(), String> {
        Ok(())
    }
}

/// Turns a declared default into the field's value: the value itself, or a text literal into
/// its `String` or a list of them into a `Vec<String>`, so declarations read as TOML does.
pub trait Declared<T> {
    /// The field's value.
    fn declared(self) -> T;
}

impl<T> Declared<T> for T {
    fn declared(self) -> T {
        self
    }
}

impl Declared<String> for &'static str {
    fn declared(self) -> String {
        self.to_owned()
    }
}

impl<const N: usize> Declared<Vec<String>> for [&'static str; N] {
    fn declared(self) -> Vec<String> {
        self.iter().map(|s| (*s).to_owned()).collect()
    }
}

/// One field as declared, for the reference.
#[derive(Debug, Clone)]
pub struct FieldInfo {
    /// The field's name in TOML.
    pub name: &'static str,
    /// Its type as the reference names it (`number`, `integer`, `string`, `bool`, `list`).
    pub kind: &'static str,
    /// Its doc comment, a line per element.
    pub doc: &'static [&'static str],
    /// The values it accepts.
    pub check: Check,
    /// Its symbol in the paper, or where its default comes from; empty when neither.
    pub source: &'static str,
}

/// One section as declared, for the reference.
#[derive(Debug, Clone)]
pub struct SectionInfo {
    /// The section's name in TOML (`nav`).
    pub key: &'static str,
    /// Its doc comment, a line per element: the first paragraph is its title.
    pub doc: &'static [&'static str],
    /// Its fields in declaration order.
    pub fields: Vec<FieldInfo>,
    /// Its default values as TOML (the reference prints them as `config show` does).
    pub defaults: toml::Table,
}

/// A value out of its range: the dotted field name and why.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// The dotted field name, e.g. `robot.radius_m`.
    pub field: &'static str,
    /// Why the value is rejected.
    pub reason: String,
}

impl FieldError {
    /// A rejection of `field` for `reason`.
    pub fn new(field: &'static str, reason: impl Into<String>) -> Self {
        Self {
            field,
            reason: reason.into(),
        }
    }
}

/// The checks among a section's fields (one field below another, …), beside the fields'
/// own ranges. Written next to the section's declaration; a section without any implements
/// it empty.
pub trait Relations {
    /// `Ok` when the fields agree with each other.
    fn relations(&self) -> Result<(), FieldError> {
        Ok(())
    }
}

/// A declared configuration section (made by [`section!`]).
pub trait Section: Relations + Default + serde::Serialize {
    /// Its declaration, for the reference.
    fn info() -> SectionInfo;
    /// Checks each field against its declared range.
    fn check_fields(&self) -> Result<(), FieldError>;
    /// Checks each field's range, then the relations among them.
    fn validate(&self) -> Result<(), FieldError> {
        self.check_fields()?;
        self.relations()
    }
}

/// The TOML table of a section's defaults.
pub fn defaults_table<S: Section>() -> toml::Table {
    // Through the text, so an f32 reads as `config show` prints it (1.1, not 1.100000023841858).
    // Config sections are plain structs of numbers, strings and lists: they always serialise.
    toml::to_string(&S::default())
        .ok()
        .and_then(|text| toml::from_str(&text).ok())
        .unwrap_or_default()
}

/// Declares a configuration section: a struct whose every field carries its doc comment,
/// `name: type = default, range` and optionally `, source "…"` (its paper symbol or where the
/// default comes from). Makes the struct (serde, `deny_unknown_fields`, missing fields
/// defaulted), its `Default` and its [`Section`] impl; the section's file implements
/// [`Relations`] beside it.
macro_rules! section {
    (
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident in $key:literal {
            $(
                $(#[doc = $doc:literal])*
                $field:ident : $ty:ty = $default:expr, $check:expr $(, source $src:literal)?;
            )*
        }
    ) => {
        $(#[doc = $sdoc])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct $name {
            $(
                $(#[doc = $doc])*
                #[doc = ""]
                #[doc = concat!("Default: `", stringify!($default), "`", $(" (", $src, ")",)? ".")]
                pub $field: $ty,
            )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    $($field: $crate::declare::Declared::<$ty>::declared($default),)*
                }
            }
        }

        impl $crate::declare::Section for $name {
            fn info() -> $crate::declare::SectionInfo {
                $crate::declare::SectionInfo {
                    key: $key,
                    doc: &[$($sdoc),*],
                    fields: vec![$(
                        $crate::declare::FieldInfo {
                            name: stringify!($field),
                            kind: <$ty as $crate::declare::Value>::KIND,
                            doc: &[$($doc),*],
                            check: $check,
                            source: concat!("" $(, $src)?),
                        },
                    )*],
                    defaults: $crate::declare::defaults_table::<Self>(),
                }
            }

            fn check_fields(&self) -> Result<(), $crate::declare::FieldError> {
                $(
                    $crate::declare::Value::check(&self.$field, &$check).map_err(|reason| {
                        $crate::declare::FieldError::new(concat!($key, ".", stringify!($field)), reason)
                    })?;
                )*
                Ok(())
            }
        }
    };
}
pub(crate) use section;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_accept_their_bounds_as_declared_and_name_the_rest() {
        assert!(positive().number(1e-6).is_ok());
        assert_eq!(
            positive().number(0.0).unwrap_err(),
            "must be > 0, got 0".to_owned()
        );
        assert!(non_negative().number(0.0).is_ok());
        assert!(positive().number(f64::NAN).is_err());
        assert!(positive().number(f64::INFINITY).is_err());
        assert!(unit().number(1.0).is_ok() && unit().number(0.0).is_ok());
        assert_eq!(
            unit().number(1.5).unwrap_err(),
            "must be in [0, 1], got 1.5".to_owned()
        );
        assert!(below(0.0, 1.0).number(1.0).is_err() && below(0.0, 1.0).number(0.0).is_ok());
        assert!(above(0.0, 1.0).number(0.0).is_err() && above(0.0, 1.0).number(1.0).is_ok());
        assert!(open(0.0, 180.0).number(180.0).is_err());
        assert_eq!(at_least(8.0).to_string(), "≥ 8");
        assert_eq!(open(0.0, 180.0).to_string(), "(0, 180)");
    }

    #[test]
    fn words_and_lists_are_checked() {
        let c = one_of(&["off", "read", "write"]);
        assert_eq!(c.to_string(), "`off`, `read` or `write`");
        assert!("read".to_owned().check(&c).is_ok());
        let err = "rwx".to_owned().check(&c).unwrap_err();
        assert!(err.contains("\"rwx\"") && err.contains("`write`"), "{err}");
        assert!(Vec::<String>::new().check(&non_empty()).is_err());
        assert!(vec![1u64].check(&non_empty()).is_ok());
        assert!(Vec::<u64>::new().check(&any()).is_ok());
        assert_eq!(any().to_string(), "");
    }
}
