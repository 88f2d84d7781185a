//! Every mistake in a `limb_model!` declaration is a compile error at the offending
//! token, saying what is allowed (the expected messages are in `tests/ui/*.stderr`).

#[test]
fn declaration_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("ui/*.rs");
}
