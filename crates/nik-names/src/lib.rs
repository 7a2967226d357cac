//! Enums chosen by name, one way for all of nik.
//!
//! Every choice nik reads from a file, a table or a command line
//! (activation, optimizer, loss, schedule, protocol, solver, path shape, …)
//! is a plain Rust enum given its names with [`named!`]:
//!
//! ```
//! #[derive(Debug, Clone, Copy, PartialEq, Eq)]
//! pub enum Fruit {
//!     Apple,
//!     BloodOrange,
//! }
//! nik_names::named!(Fruit, "fruit" {
//!     Apple => "apple",
//!     BloodOrange => "blood-orange",
//! });
//!
//! use nik_names::Named;
//! assert_eq!(Fruit::ALL, [Fruit::Apple, Fruit::BloodOrange]);
//! assert_eq!(Fruit::BloodOrange.name(), "blood-orange");
//! assert_eq!(Fruit::Apple.to_string(), "apple");
//! assert_eq!(" Blood-Orange ".parse::<Fruit>(), Ok(Fruit::BloodOrange));
//! let e = "pear".parse::<Fruit>().unwrap_err();
//! assert_eq!(e.to_string(), "unknown fruit `pear`; expected one of: apple, blood-orange");
//! assert_eq!(Fruit::names(), "apple, blood-orange");
//! assert_eq!(<Fruit as Named>::WHAT, "fruit");
//! ```
//!
//! The macro gives the enum an inherent `ALL` array and `name()`, the
//! [`Named`] trait, `Display` (the name) and `FromStr` (surrounding spaces
//! and ASCII case ignored; the error is [`ParseNameError`], listing the
//! names). Serde names stay with each enum's `#[serde(rename…)]`; each
//! crate tests that they agree with `name()`.
//!
//! Errors speak of the thing (`unknown solver`), never of a command-line
//! flag: the CLI adds its hints.
//!
//! This crate depends on nothing but `thiserror` and must stay that way
//! (every nik crate may use it).

/// A name that is none of the accepted ones.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{got}`; expected one of: {expected}")]
pub struct ParseNameError {
    /// What was being named, e.g. `"optimizer"`.
    pub what: &'static str,
    /// The text given, as given.
    pub got: String,
    /// The accepted names, comma-separated, in declaration order.
    pub expected: String,
}

/// An enum whose values have one name each (see [`named!`]).
pub trait Named: Copy + Sized + 'static {
    /// What a value names, for errors: `"activation"`, `"solver"`, ….
    const WHAT: &'static str;
    /// Every value, in declaration order.
    const ALL: &'static [Self];

    /// The name used in files, tables and command lines.
    fn name(self) -> &'static str;

    /// The value named `s`, surrounding spaces and ASCII case ignored.
    fn from_name(s: &str) -> Result<Self, ParseNameError> {
        let wanted = s.trim();
        Self::ALL
            .iter()
            .copied()
            .find(|v| v.name().eq_ignore_ascii_case(wanted))
            .ok_or_else(|| ParseNameError {
                what: Self::WHAT,
                got: s.to_string(),
                expected: Self::names(),
            })
    }

    /// Every name, comma-separated, in declaration order.
    fn names() -> String {
        Self::ALL
            .iter()
            .map(|v| v.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Names the variants of an existing enum: `named!(Type, "what" {
/// Variant => "name", … })`. Generates `Type::ALL` (an array, declaration
/// order), `Type::name`, [`Named`], `Display` and `FromStr`.
#[macro_export]
macro_rules! named {
    ($ty:ident, $what:literal { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every value, in declaration order.
            pub const ALL: [$ty; [$($name),+].len()] = [$($ty::$variant),+];

            /// The name used in files, tables and command lines.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl $crate::Named for $ty {
            const WHAT: &'static str = $what;
            const ALL: &'static [$ty] = &$ty::ALL;
            fn name(self) -> &'static str {
                $ty::name(self)
            }
        }

        impl ::core::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str($ty::name(*self))
            }
        }

        impl ::core::str::FromStr for $ty {
            type Err = $crate::ParseNameError;
            /// The value of a name (surrounding spaces and ASCII case ignored).
            fn from_str(s: &str) -> ::core::result::Result<Self, Self::Err> {
                <$ty as $crate::Named>::from_name(s)
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::Named;

    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Shade {
        Light,
        Dark,
        PitchBlack,
    }
    named!(Shade, "shade" {
        Light => "light",
        Dark => "dark",
        PitchBlack => "pitch+black",
    });

    #[test]
    fn names_round_trip_in_order() {
        assert_eq!(Shade::ALL, [Shade::Light, Shade::Dark, Shade::PitchBlack]);
        assert_eq!(<Shade as Named>::ALL, &Shade::ALL);
        for s in Shade::ALL {
            assert_eq!(s.to_string().parse::<Shade>(), Ok(s));
            assert_eq!(s.to_string(), s.name());
        }
        assert_eq!("\tDARK ".parse::<Shade>(), Ok(Shade::Dark));
        assert_eq!("Pitch+Black".parse::<Shade>(), Ok(Shade::PitchBlack));
    }

    #[test]
    fn unknown_names_list_the_choices() {
        let e = " dusk".parse::<Shade>().unwrap_err();
        assert_eq!(e.what, "shade");
        assert_eq!(e.got, " dusk");
        assert_eq!(e.expected, "light, dark, pitch+black");
        assert_eq!(
            e.to_string(),
            "unknown shade ` dusk`; expected one of: light, dark, pitch+black"
        );
        assert!("".parse::<Shade>().is_err());
    }
}
