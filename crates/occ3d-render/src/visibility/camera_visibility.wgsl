// Camera visibility (Algorithm 3), the GPU pass of crate occ3d-render's `camera_visibility`.
//
// Each invocation runs the steps of one pixel ray's voxel traversal, set up on the CPU by the
// core's `VoxelRay` (clipping, EPS nudge, first voxel), exactly as `VoxelRay::for_each_flat`
// runs them: it marks each voxel it visits in the `seen` bit map and stops after the first
// occupied one. The loop only compares and adds f64 values, which IEEE 754 hardware rounds as
// the CPU does, so the marked set is the CPU's to the bit (tested on lavapipe).

struct Ray {
    // Segment parameter of the next face along x, y, z; FAR where no step remains.
    t_max: array<f64, 3>,
    // Parameter between faces along x, y, z; FAR where no step remains.
    t_delta: array<f64, 3>,
    // Flat index of the first voxel.
    flat: u32,
    // Steps left along x (low 16 bits) and y (high 16 bits).
    remaining_xy: u32,
    // Steps left along z (low 16 bits); bits 16, 17, 18: x, y, z step backwards.
    remaining_z_signs: u32,
    pad: u32,
}

struct Params {
    // Flat strides of a step along x and y (z's is 1).
    stride_x: i32,
    stride_y: i32,
    // Rays in this dispatch.
    count: u32,
    pad: u32,
}

@group(0) @binding(0) var<storage, read> rays: array<Ray>;
@group(0) @binding(1) var<storage, read> occupied: array<u32>;
@group(0) @binding(2) var<storage, read_write> seen: array<atomic<u32>>;
@group(0) @binding(3) var<uniform> params: Params;

// Stands for the CPU's infinity: larger than any segment parameter a step can reach.
const FAR: f64 = 1e300lf;

// Marks voxel `f` seen; true when it is occupied (the ray stops there).
fn visit(f: i32) -> bool {
    let word = u32(f) >> 5u;
    let bit = 1u << (u32(f) & 31u);
    if (atomicLoad(&seen[word]) & bit) == 0u {
        atomicOr(&seen[word], bit);
    }
    return (occupied[word] & bit) != 0u;
}

fn signed_stride(stride: i32, backwards: bool) -> i32 {
    return select(stride, -stride, backwards);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.count {
        return;
    }
    let ray = rays[i];
    var tx = ray.t_max[0];
    var ty = ray.t_max[1];
    var tz = ray.t_max[2];
    let dx = ray.t_delta[0];
    let dy = ray.t_delta[1];
    let dz = ray.t_delta[2];
    var rx = ray.remaining_xy & 0xffffu;
    var ry = ray.remaining_xy >> 16u;
    var rz = ray.remaining_z_signs & 0xffffu;
    let sx = signed_stride(params.stride_x, (ray.remaining_z_signs & 0x10000u) != 0u);
    let sy = signed_stride(params.stride_y, (ray.remaining_z_signs & 0x20000u) != 0u);
    let sz = signed_stride(1, (ray.remaining_z_signs & 0x40000u) != 0u);
    var flat = i32(ray.flat);
    if visit(flat) {
        return;
    }
    var left = rx + ry + rz;
    loop {
        if left == 0u {
            break;
        }
        left -= 1u;
        // The axis whose next face comes first; ties go to the later axis.
        if tx < ty && tx < tz {
            flat += sx;
            rx -= 1u;
            tx = select(tx + dx, FAR, rx == 0u);
        } else if ty < tz {
            flat += sy;
            ry -= 1u;
            ty = select(ty + dy, FAR, ry == 0u);
        } else {
            flat += sz;
            rz -= 1u;
            tz = select(tz + dz, FAR, rz == 0u);
        }
        if visit(flat) {
            return;
        }
    }
}
