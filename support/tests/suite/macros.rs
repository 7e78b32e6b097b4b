//! One definition for the variants of a test that differ only in the number of
//! techniques `N` or the float type `F` (the `_1`, `_2`, `_3`, `_8` and `_f32`
//! tests), so that the variants cannot drift apart.

/// Property tests, one per listed variant, from one definition.
///
/// The definition is generic in a size and a float type: its strategies and
/// its body name them by the identifiers in angle brackets, which each variant
/// binds (as a `const` and a `type`):
///
/// ```ignore
/// proptest_variants! {
///     /// After any sequence of operations, the invariants hold.
///     fn <N, F>(config in config_of::<N, F>(), ops in ops::<F>(N)) {
///         run_ops(config, &ops)?;
///     }
///     invariants_hold_for_1 = <1, f64>;
///     invariants_hold_for_1_f32 = <1, f32>;
/// }
/// ```
///
/// `fn <F>(...)` is generic in the float type alone, its variants
/// `name = <f64>;`. The tests take the `proptest_config()` of the module that
/// invokes the macro.
macro_rules! proptest_variants {
    (@one [$(#[$meta:meta])*] $N:ident = $n:expr, $F:ident = $f:ty; $name:ident
        ($($arg:pat in $strategy:expr),+ $(,)?) $body:block) => {
        ::proptest::proptest! {
            #![proptest_config(proptest_config())]
            $(#[$meta])*
            #[test]
            fn $name($($arg in {
                #[allow(dead_code)]
                const $N: usize = $n;
                #[allow(dead_code)]
                type $F = $f;
                $strategy
            }),+) {
                #[allow(dead_code)]
                const $N: usize = $n;
                #[allow(dead_code)]
                type $F = $f;
                $body
            }
        }
    };
    // One variant at a time: the attributes repeat for each, which a plain
    // repetition over the variants could not transcribe.
    ($(#[$meta:meta])* fn <$N:ident, $F:ident> $args:tt $body:block
        $name:ident = <$n:expr, $f:ty>; $($rest:tt)*) => {
        proptest_variants!(@one [$(#[$meta])*] $N = $n, $F = $f; $name $args $body);
        proptest_variants!($(#[$meta])* fn <$N, $F> $args $body $($rest)*);
    };
    ($(#[$meta:meta])* fn <$N:ident, $F:ident> $args:tt $body:block) => {};
    ($(#[$meta:meta])* fn <$F:ident> $args:tt $body:block $name:ident = <$f:ty>; $($rest:tt)*) => {
        proptest_variants!(@one [$(#[$meta])*] UNUSED_SIZE = 0, $F = $f; $name $args $body);
        proptest_variants!($(#[$meta])* fn <$F> $args $body $($rest)*);
    };
    ($(#[$meta:meta])* fn <$F:ident> $args:tt $body:block) => {};
}

/// Plain tests, one per listed float type, from one definition generic in the
/// float type: `fn <F>() { ... }` followed by the variants `name = <f64>;`.
macro_rules! test_variants {
    ($(#[$meta:meta])* fn <$F:ident>() $body:block $name:ident = <$f:ty>; $($rest:tt)*) => {
        $(#[$meta])*
        #[test]
        fn $name() {
            type $F = $f;
            $body
        }
        test_variants!($(#[$meta])* fn <$F>() $body $($rest)*);
    };
    ($(#[$meta:meta])* fn <$F:ident>() $body:block) => {};
}
