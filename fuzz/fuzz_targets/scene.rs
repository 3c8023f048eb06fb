//! Scene files: any text is a valid scene or an error; a valid one builds a
//! simulator that steps.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(scene) = serde_json::from_slice::<chahan::scene::SceneFile>(data) {
        if scene.sim.heightfield_cells <= 40 && scene.sim.field_layers <= 40 {
            if let Ok(mut sim) = chahan::sim::Simulator::new(scene.sim, 1) {
                sim.step(&chahan::sim::pan::PanPose::default());
            }
        }
    }
});
