//! Why: the committed image-quality tree (`agents/vision/data/quality-tree.json`) must be
//! what `cargo run --release --example train_quality` writes at this commit, byte for
//! byte (issue 14 item 2): this runs the example's training runs (the same functions,
//! every training run, on every core; not the evaluation runs, which do not change the
//! tree) and compares the bytes. When it fails, the detector, the
//! renderer, the suite or the training changed what the tree learns from: rerun the
//! example, commit the new tree, and regenerate the baselines (the tree sets each frame's
//! quality class).

#[path = "../examples/train_quality.rs"]
#[allow(dead_code)]
mod train_quality;

#[test]
fn train_quality_reproduces_the_committed_tree_byte_for_byte() {
    let scenarios = fieldsim::suite::load_all(&[]).expect("the scenario suite loads");
    let trained = train_quality::tree_json(&scenarios, train_quality::threads());
    let committed = std::fs::read_to_string(train_quality::tree_path()).expect("the tree");
    assert!(
        trained == committed,
        "agents/vision/data/quality-tree.json is not what train_quality writes now \
         ({} bytes trained, {} committed): run `cargo run --release --example \
         train_quality`, commit the tree and regenerate the baselines",
        trained.len(),
        committed.len()
    );
}
