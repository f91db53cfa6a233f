//! The library carries the build id of the sources it was built from, as
//! `dropjump-modeldesc` computes it from them now (the packager computes it the same way at
//! its own build, and packs no library whose id differs).

#[test]
fn the_build_id_is_the_hash_of_the_sources_on_disk() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let hash = dropjump_modeldesc::source::source_hash(root).unwrap();
    assert_eq!(
        dropjump_fmu::BUILD_ID,
        dropjump_modeldesc::source::build_id(hash)
    );
}
