//! The README's table of learner settings is the declaration's (hil/src/learn/config/mod.rs): a
//! setting added, renamed or changed there fails here until the README says the same.

const START: &str = "<!-- settings -->\n";
const END: &str = "<!-- /settings -->";

#[test]
fn the_readmes_settings_table_is_the_declarations() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md");
    let readme = std::fs::read_to_string(path).expect("the workspace's README.md");
    let found = readme.split_once(START).and_then(|(_, rest)| rest.split_once(END)).map_or("", |(t, _)| t);
    let expected = hil::learn::config::settings_table();
    assert!(
        found.trim() == expected.trim(),
        "README.md's learner-settings table differs from the declaration; it should read:\n\n{START}{expected}{END}\n"
    );
}
