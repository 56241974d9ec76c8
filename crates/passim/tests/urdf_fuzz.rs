//! No input makes the URDF reader panic: mutated versions of `robots/paper-rigid.urdf`
//! (numbers replaced by junk, truncations, deletions) and a very deep chain are read to
//! an `Ok` or an `Err`.

use std::path::PathBuf;

use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use proptest::prelude::*;

fn text() -> String {
    std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/paper-rigid.urdf")).unwrap()
}

const JUNK: [&str; 12] = [
    "nan", "inf", "-inf", "1e400", "-1e300", "", "abc", "-0", "1e-320", "0 0", "1,2", "1e10",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn mutated_files_are_read_or_refused(which in 0usize..200, junk in 0usize..JUNK.len(), cut in 0usize..4000, len in 0usize..50, x in -1e3f64..1e3) {
        let t = text();
        // Every attribute value, in order.
        let values: Vec<(usize, usize)> = t
            .match_indices("=\"")
            .map(|(i, _)| i + 2)
            .map(|s| (s, s + t[s..].find('"').unwrap()))
            .collect();
        let (s, e) = values[which % values.len()];
        let replacement = if which % 3 == 0 { x.to_string() } else { JUNK[junk].to_string() };
        let mutated = format!("{}{}{}", &t[..s], replacement, &t[e..]);
        let _ = urdf::parse(&mutated, "mutated.urdf", &UrdfOptions::default());
        let cut = cut.min(t.len());
        if t.is_char_boundary(cut) {
            let _ = urdf::parse(&t[..cut], "truncated.urdf", &UrdfOptions::default());
            let end = (cut + len).min(t.len());
            if t.is_char_boundary(end) {
                let deleted = format!("{}{}", &t[..cut], &t[end..]);
                let _ = urdf::parse(&deleted, "deleted.urdf", &UrdfOptions::default());
            }
        }
    }
}

#[test]
fn a_deep_chain_is_read_without_overflowing_the_stack() {
    let n = 20_000;
    let mut t = String::from("<robot name=\"chain\"><link name=\"l0\"/>");
    for i in 1..=n {
        t.push_str(&format!(
            "<link name=\"l{i}\"/><joint name=\"j{i}\" type=\"fixed\"><parent link=\"l{}\"/><child link=\"l{i}\"/></joint>",
            i - 1
        ));
    }
    t.push_str("</robot>");
    let err = urdf::parse(&t, "chain.urdf", &UrdfOptions::default()).unwrap_err();
    assert!(err.to_string().contains("wheels"), "{err}");
}
