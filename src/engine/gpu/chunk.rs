//! Chunk planning: how many cases one dispatch may take, and the workgroup grid for it.
//! Pure arithmetic on the limits, so it is tested without an adapter.

use super::layout::WORKGROUP_SIZE;

/// The limits a dispatch and a readback must respect: the device's, or lower ones forced
/// through the test hook (`GpuOptions::limits`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DispatchLimits {
    pub max_workgroups_per_dimension: u32,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_texture_dimension_2d: u32,
}

impl DispatchLimits {
    pub fn of(l: &wgpu::Limits) -> Self {
        DispatchLimits {
            max_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
            max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
            max_buffer_size: l.max_buffer_size,
            max_texture_dimension_2d: l.max_texture_dimension_2d,
        }
    }

    /// The lower of each limit.
    pub fn min(self, o: Self) -> Self {
        DispatchLimits {
            max_workgroups_per_dimension: self
                .max_workgroups_per_dimension
                .min(o.max_workgroups_per_dimension),
            max_storage_buffer_binding_size: self
                .max_storage_buffer_binding_size
                .min(o.max_storage_buffer_binding_size),
            max_buffer_size: self.max_buffer_size.min(o.max_buffer_size),
            max_texture_dimension_2d: self
                .max_texture_dimension_2d
                .min(o.max_texture_dimension_2d),
        }
    }

    /// Cases per chunk when each case takes `bytes_per_case` in its largest buffer: one
    /// buffer and one binding must hold the chunk, and its workgroups must fit in a
    /// `max_per_dim x max_per_dim` dispatch; `target` caps it so that readback of one chunk
    /// overlaps the computation of the next. At least one workgroup's worth when the limits
    /// allow it, never 0.
    pub fn chunk_cases(&self, bytes_per_case: u64, target: u64) -> u64 {
        let by_memory = self
            .max_storage_buffer_binding_size
            .min(self.max_buffer_size)
            / bytes_per_case;
        let d = self.max_workgroups_per_dimension.max(1) as u64;
        let by_dispatch = d * d * WORKGROUP_SIZE as u64;
        let n = by_memory.min(by_dispatch).min(target).min(u32::MAX as u64);
        // Whole workgroups keep the 2D dispatch tidy; fall back to the raw count when tiny.
        let whole = n / WORKGROUP_SIZE as u64 * WORKGROUP_SIZE as u64;
        if whole > 0 {
            whole
        } else {
            n.max(1)
        }
    }
}

/// Workgroups `(x, y)` of a 2D dispatch that covers `count` invocations, and the stride of
/// its rows in invocations (`x * WORKGROUP_SIZE`). None when it cannot fit the limit.
pub fn dispatch_size(count: u32, max_per_dim: u32) -> Option<(u32, u32, u32)> {
    let groups = count.div_ceil(WORKGROUP_SIZE).max(1);
    let x = groups.min(max_per_dim.max(1));
    let y = groups.div_ceil(x);
    (y <= max_per_dim).then_some((x, y, x * WORKGROUP_SIZE))
}

/// `(first, count)` of each chunk of `per_chunk` cases covering `0..total`.
pub fn chunks(total: u64, per_chunk: u64) -> impl Iterator<Item = (u64, u64)> {
    let per = per_chunk.max(1);
    (0..total.div_ceil(per)).map(move |k| {
        let first = k * per;
        (first, per.min(total - first))
    })
}

/// Rows and columns of a render tile: at most the texture limit on each side, at most
/// `max_pixels` (and a readback buffer of 256-byte aligned rows within `max_buffer_size`).
pub fn tile_size(cols: u32, rows: u32, l: &DispatchLimits, max_pixels: u64) -> (u32, u32) {
    let w = cols.min(l.max_texture_dimension_2d).max(1);
    let row_bytes = (w as u64 * 4).div_ceil(256) * 256;
    let by_pixels = (max_pixels / w as u64).max(1);
    let by_buffer = (l.max_buffer_size / row_bytes).max(1);
    let h = (rows as u64)
        .min(l.max_texture_dimension_2d as u64)
        .min(by_pixels)
        .min(by_buffer)
        .max(1);
    (w, h as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim(wg: u32, binding: u64, buffer: u64) -> DispatchLimits {
        DispatchLimits {
            max_workgroups_per_dimension: wg,
            max_storage_buffer_binding_size: binding,
            max_buffer_size: buffer,
            max_texture_dimension_2d: 8192,
        }
    }

    #[test]
    fn chunk_respects_every_limit() {
        // lavapipe: 128 MiB binding, 65535 workgroups: memory decides (32 Mi f32).
        let l = lim(65535, 128 << 20, (2 << 30) - 1);
        assert_eq!(l.chunk_cases(4, u64::MAX), 32 << 20);
        assert_eq!(l.chunk_cases(8, u64::MAX), 16 << 20);
        // The buffer size limit below the binding limit.
        assert_eq!(
            lim(65535, 1 << 30, 1 << 20).chunk_cases(4, u64::MAX),
            1 << 18
        );
        // The dispatch limit: 3 x 3 workgroups of 64.
        assert_eq!(lim(3, 1 << 30, 1 << 30).chunk_cases(4, u64::MAX), 9 * 64);
        // The target.
        assert_eq!(l.chunk_cases(4, 1000), 960);
        // Tiny limits still give a chunk.
        assert_eq!(lim(1, 12, 12).chunk_cases(4, u64::MAX), 3);
    }

    #[test]
    fn dispatch_covers_count_within_limit() {
        for (count, max) in [
            (1u32, 65535u32),
            (64, 65535),
            (65, 65535),
            (100_000, 3),
            (577, 3),
        ] {
            match dispatch_size(count, max) {
                Some((x, y, stride)) => {
                    assert!(x <= max && y <= max);
                    assert_eq!(stride, x * 64);
                    // Every invocation index < count is reached: y rows of `stride`.
                    assert!(y as u64 * stride as u64 >= count as u64);
                    // No whole row of workgroups is wasted.
                    assert!(((y - 1) as u64 * stride as u64) < count as u64);
                }
                None => assert!(count.div_ceil(64) > max * max),
            }
        }
        assert!(dispatch_size(100_000, 3).is_none());
    }

    #[test]
    fn chunks_partition_the_range() {
        for (total, per) in [(0u64, 5u64), (10, 5), (11, 5), (4, 10), (1 << 28, 1 << 24)] {
            let c: Vec<_> = chunks(total, per).collect();
            let mut next = 0;
            for &(first, count) in &c {
                assert_eq!(first, next);
                assert!(count > 0 && count <= per);
                next += count;
            }
            assert_eq!(next, total);
        }
    }

    #[test]
    fn tiles_fit_texture_pixels_and_buffer() {
        let l = lim(65535, 128 << 20, (2 << 30) - 1);
        assert_eq!(
            tile_size(
                16384,
                16384,
                &DispatchLimits {
                    max_texture_dimension_2d: 16384,
                    ..l
                },
                1 << 24
            ),
            (16384, 1024)
        );
        assert_eq!(tile_size(20000, 3, &l, 1 << 24), (8192, 3));
        assert_eq!(
            tile_size(
                100,
                100,
                &DispatchLimits {
                    max_texture_dimension_2d: 16,
                    ..l
                },
                1 << 24
            ),
            (16, 16)
        );
    }
}
