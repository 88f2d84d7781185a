//! Enums named by a keyword on the command line and in files (`male`, `de-leva`,
//! `paper`): one macro writes the keyword table, `as_str`, `Display` and a `FromStr`
//! that trims and ignores ASCII case, so the three such enums (`Sex`, `BspTable`,
//! `InertiaConvention`) cannot drift apart in how they read and print.

/// `keyword_enum! { #[attrs] pub enum Name; error = |input| expr; { #[attrs] Variant => "text", .. } }`
/// defines the enum with `Name::ALL` (the variants in order), `as_str`, `Display` and
/// `FromStr` (its `Err` the type of the error expression, built from the input as given).
macro_rules! keyword_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident;
        error($err:ty) = |$input:ident| $make_err:expr;
        { $( $(#[$vmeta:meta])* $variant:ident => $text:literal ),+ $(,)? }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $( $(#[$vmeta])* $variant ),+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: [$name; [$($text),+].len()] = [$($name::$variant),+];

            /// The keyword on the command line and in output.
            pub fn as_str(self) -> &'static str {
                match self {
                    $( $name::$variant => $text ),+
                }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $err;
            /// The keyword, trimmed, in any ASCII case.
            fn from_str($input: &str) -> Result<Self, $err> {
                let t = $input.trim();
                $name::ALL
                    .into_iter()
                    .find(|v| v.as_str().eq_ignore_ascii_case(t))
                    .ok_or_else(|| $make_err)
            }
        }
    };
}

pub(crate) use keyword_enum;
