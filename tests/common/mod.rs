//! Checks shared by the GPU test files (each uses some of them).
#![allow(dead_code)]

use sweetspot::engine::gpu::layout::StructLayout;

/// Every Rust twin of a WGSL struct has the struct's size, field count, field order and field
/// offsets as naga computes them from `modules`. Returns each struct's name, type handle
/// and size, for checks of the caller's own.
pub fn assert_struct_layouts(
    modules: &[naga::Module],
    layouts: Vec<StructLayout>,
) -> Vec<(&'static str, naga::Handle<naga::Type>, usize)> {
    let mut found = Vec::new();
    for (name, size, fields) in layouts {
        let (h, ty) = modules
            .iter()
            .flat_map(|m| m.types.iter())
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no WGSL struct {name}"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        assert_eq!(*span as usize, size, "{name}: size");
        assert_eq!(members.len(), fields.len(), "{name}: field count");
        for (member, (f, off)) in members.iter().zip(&fields) {
            assert_eq!(member.name.as_deref(), Some(*f), "{name}: field order");
            assert_eq!(member.offset as usize, *off, "{name}.{f}: offset");
        }
        found.push((name, h, size));
    }
    found
}

/// The first adapter with `opts` (lavapipe where there is no GPU): a failure, not a skip,
/// when there is none.
pub fn open_adapter(opts: sweetspot::engine::gpu::GpuOptions) -> sweetspot::engine::gpu::GpuEngine {
    match sweetspot::engine::gpu::GpuEngine::first_available(opts) {
        Ok(Some(e)) => e,
        Ok(None) => panic!("no GPU adapter (install mesa-vulkan-drivers for lavapipe)"),
        Err(e) => panic!("opening the adapter failed: {e}"),
    }
}
