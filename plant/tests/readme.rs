//! The README's scene-key table is the declarations' (plant/src/scene/keys.rs): a key added,
//! renamed or changed there fails here until the README says the same.

#[test]
fn the_readmes_scene_key_table_is_the_declarations() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md");
    let readme = std::fs::read_to_string(path).expect("the workspace's README.md");
    let expected = plant::key_table();
    let found = plant::readme_table(&readme).unwrap_or_default();
    assert!(
        found.trim() == expected.trim(),
        "README.md's scene-key table differs from the declarations; it should read:\n\n{}\n{expected}{}\n",
        plant::KEY_TABLE_START,
        plant::KEY_TABLE_END
    );
}
