//! Bad models are compile errors with a span on the macro argument, never a panic: each case in
//! tests/ui has its expected compiler output beside it.

#[test]
fn bad_models_are_compile_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
