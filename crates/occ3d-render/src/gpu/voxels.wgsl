// Voxel ray marching: each pixel's ray (an affine function of the pixel, see render/view.rs, or
// bent by a dataset camera's lens distortion) is
// traversed Amanatides-Woo style through a 4^3 brick table, skipping empty bricks, then voxel by
// voxel inside occupied ones, testing the bits of the brick's occupancy mask; the display code of
// the first occupied voxel is read once, after the march, and shaded per face with thin dark
// edges. A second target receives 1 + the flat index of the voxel hit (0 for none).

struct Params {
    origin: vec4<f32>,
    ox: vec4<f32>,
    oy: vec4<f32>,
    dir0: vec4<f32>,
    dx: vec4<f32>,
    dy: vec4<f32>,
    grid_min: vec4<f32>,
    inv_voxel: vec4<f32>,
    // xyz: voxels per axis; w: log2 of the width of the brick pool texture's layers.
    dims: vec4<u32>,
    background: vec4<f32>,
    // Ego box in voxel units; ego_min.w = 1 draws it.
    ego_min: vec4<f32>,
    ego_max: vec4<f32>,
    // x: voxel opacity over the camera image; y: edge width (pixels); z: log2 of the height of
    // the brick pool texture's layers.
    style: vec4<f32>,
    // World -> clip space of this view, and the grid box in world coordinates.
    to_clip: mat4x4<f32>,
    box_min: vec4<f32>,
    box_max: vec4<f32>,
    // A distorted lens (pipelines with LENS): k1, k2, p1, p2; fx, fy, cx, cy; k3, skew; and the
    // camera -> ego rotation's columns. The direction is then R (undistort(K^-1 pixel), 1).
    lens_k: vec4<f32>,
    lens_f: vec4<f32>,
    lens_x: vec4<f32>,
    lens_r0: vec4<f32>,
    lens_r1: vec4<f32>,
    lens_r2: vec4<f32>,
};

@group(0) @binding(0) var<uniform> P: Params;
// Per brick: 0 or 1 + pool slot, the occupancy mask's low and high words (bit l of local voxel
// l = (x * BRICK + y) * BRICK + z), padding.
@group(0) @binding(1) var brick_table: texture_3d<u32>;
@group(0) @binding(2) var brick_pool: texture_3d<u32>;
// The palette lives in a uniform block: llvmpipe pays for texture fetches even in branches no
// pixel of a SIMD group takes.
@group(0) @binding(3) var<uniform> palette: array<vec4<f32>, 256>;
@group(0) @binding(4) var camera_image: texture_2d<f32>;

// Pipeline constants: whether a camera image lies under the voxels, and whether the rays are
// bent by a lens. Constants rather than uniforms: llvmpipe runs a branch on a uniform for every
// pixel whichever way it goes, so pipelines without an image or a lens carry no texture fetch
// and no Newton steps at all.
override OVERLAY: bool = false;
override LENS: bool = false;

struct FragOut {
    @location(0) color: vec4<f32>,
    @location(1) id: u32,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i >> 1u) * 4 - 1);
    return vec4<f32>(x, y, 0.0, 1.0);
}

// The 12 triangles of the grid box (corner bits: x = 1, y = 2, z = 4). Drawn with front faces
// culled, the back faces cover each pixel whose ray can reach the grid exactly once, from inside
// the box too; pixels outside are never shaded.
const BOX: array<u32, 36> = array<u32, 36>(
    0u, 2u, 1u, 1u, 2u, 3u, 4u, 5u, 6u, 5u, 7u, 6u,
    0u, 1u, 4u, 1u, 5u, 4u, 2u, 6u, 3u, 3u, 6u, 7u,
    0u, 4u, 2u, 2u, 4u, 6u, 1u, 3u, 5u, 3u, 7u, 5u,
);

@vertex
fn vs_box(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    if LENS {
        // Bent rays have no projection: one screen-covering triangle, wound to survive the
        // front-face culling, and the other vertices degenerate.
        if i >= 3u {
            return vec4<f32>(0.0, 0.0, 0.0, 1.0);
        }
        let x = select(-1.0, 3.0, i == 2u);
        let y = select(-1.0, 3.0, i == 1u);
        return vec4<f32>(x, y, 0.0, 1.0);
    }
    let c = BOX[i];
    let bits = vec3<f32>(f32(c & 1u), f32((c >> 1u) & 1u), f32((c >> 2u) & 1u));
    let p = mix(P.box_min.xyz, P.box_max.xyz, bits);
    return P.to_clip * vec4<f32>(p, 1.0);
}

// Brick edge in voxels, set from render/bricks.rs when the pipelines are made.
override BRICK: u32 = 4u;
// A bound on a ray's iterations (a ray crosses at most the sum of the grid's sides, once per
// voxel; this is 4x that for 3200 x 3200 x 128). A constant, not a uniform: lavapipe inlines
// uniforms that bound loops into the shader and compiles it again whenever their values change.
const MAX_STEPS: u32 = 32768u;

fn code_at(brick: u32, local: vec3<u32>) -> u32 {
    let l = (local.x * BRICK + local.y) * BRICK + local.z;
    let texel = brick * (BRICK * BRICK * BRICK / 4u) + l / 4u;
    // Layer sides are powers of two: dims.w = log2 width, style.z = log2 height.
    let wb = P.dims.w;
    let hb = u32(P.style.z);
    let xy = vec2<u32>(texel & ((1u << wb) - 1u), (texel >> wb) & ((1u << hb) - 1u));
    let word = textureLoad(brick_pool, vec3<u32>(xy, texel >> (wb + hb)), 0).r;
    return (word >> (8u * (l % 4u))) & 0xffu;
}

fn safe_inv(d: vec3<f32>) -> vec3<f32> {
    let tiny = vec3<f32>(1e-20);
    let s = select(vec3<f32>(-1.0), vec3<f32>(1.0), d >= vec3<f32>(0.0));
    return 1.0 / select(d, s * tiny, abs(d) < tiny);
}

/// Which axis Algorithm 1 steps: x if strictly first, else y if before z, else z.
fn first_axis(v: vec3<f32>) -> vec3<bool> {
    let x = v.x < v.y && v.x < v.z;
    let y = !x && v.y < v.z;
    return vec3<bool>(x, y, !x && !y);
}

/// The index of the one true lane of a `first_axis` result.
fn axis_of(m: vec3<bool>) -> u32 {
    return select(select(2u, 1u, m.y), 0u, m.x);
}

fn argmax3(v: vec3<f32>) -> u32 {
    return select(select(2u, 1u, v.y > v.z), 0u, v.x > v.y && v.x > v.z);
}

struct Hit {
    found: bool,
    t: f32,
    axis: u32,
    voxel: vec3<i32>,
    code: u32,
};

// The march of the ray o + t d (voxel units); `inv` is safe_inv(d).
fn march(o: vec3<f32>, d: vec3<f32>, inv: vec3<f32>) -> Hit {
    var hit = Hit(false, 0.0, 2u, vec3<i32>(0), 0u);
    let dims = vec3<f32>(P.dims.xyz);
    let ta = (vec3<f32>(0.0) - o) * inv;
    let tb = (dims - o) * inv;
    let near = min(ta, tb);
    let far = max(ta, tb);
    let t0 = max(max(near.x, near.y), max(near.z, 0.0));
    let t1 = min(min(far.x, far.y), far.z);
    if t0 > t1 {
        return hit;
    }
    let stepf = select(vec3<f32>(-1.0), vec3<f32>(1.0), d >= vec3<f32>(0.0));
    let step = vec3<i32>(stepf);
    let ahead = select(vec3<f32>(0.0), vec3<f32>(1.0), step > vec3<i32>(0));
    let tdelta = abs(inv);
    let idims = vec3<i32>(P.dims.xyz);
    var t = t0;
    var axis = argmax3(near);
    var cur = enter_voxel(o, d, t, stepf, idims);
    var tmax = (vec3<f32>(cur) + ahead - o) * inv;
    var entry = vec4<u32>(0u);
    // Every iteration does the same work, a voxel step or a jump out of an empty brick chosen by
    // selects: llvmpipe runs both sides of a branch its pixels disagree on, and the jump lands in
    // the next brick's first voxel at once instead of in an extra restart iteration.
    for (var i = 0u; i < MAX_STEPS; i = i + 1u) {
        let brick = vec3<u32>(cur) / BRICK;
        entry = textureLoad(brick_table, brick, 0);
        let local = vec3<u32>(cur) % BRICK;
        let l = (local.x * BRICK + local.y) * BRICK + local.z;
        if ((select(entry.z, entry.y, l < 32u) >> (l & 31u)) & 1u) != 0u {
            hit = Hit(true, t, axis, cur, 0u);
            break;
        }
        let empty = (entry.y | entry.z) == 0u;
        // The next voxel, stepping along the axis whose face comes first.
        let m = first_axis(tmax);
        let t_voxel = min(min(tmax.x, tmax.y), tmax.z);
        // Or where the ray leaves this empty brick.
        let te = (vec3<f32>(brick * BRICK) + ahead * f32(BRICK) - o) * inv;
        let em = first_axis(te);
        let t_brick = min(min(te.x, te.y), te.z);
        if select(t_voxel > t1, t_brick >= t1, empty) {
            break;
        }
        t = select(t_voxel, t_brick, empty);
        axis = axis_of(select(m, em, vec3<bool>(empty)));
        // The first voxel of the next brick: across the exit face by index, not by nudging the
        // exit point, which at a thousand voxels from the origin is below f32's resolution and
        // left rays spinning in place until the step bound; along the other axes the exit
        // point's voxel, kept inside this brick's slab.
        let lo = vec3<i32>(brick * BRICK);
        let slab = clamp(vec3<i32>(floor(o + d * t_brick)), lo, lo + vec3<i32>(i32(BRICK) - 1));
        let across = select(lo - vec3<i32>(1), lo + vec3<i32>(i32(BRICK)), step > vec3<i32>(0));
        let jumped = select(slab, across, em);
        cur = select(cur + select(vec3<i32>(0), step, m), jumped, vec3<bool>(empty));
        tmax = select(
            tmax + select(vec3<f32>(0.0), tdelta, m),
            (vec3<f32>(jumped) + ahead - o) * inv,
            vec3<bool>(empty),
        );
        if any(cur < vec3<i32>(0)) || any(cur >= idims) {
            break;
        }
    }
    if hit.found {
        // The one pool read of the pixel, out of the loop.
        hit.code = code_at(entry.x - 1u, vec3<u32>(hit.voxel) % BRICK);
    }
    return hit;
}

/// The voxel the ray enters at parameter t, nudged along the ray into it.
fn enter_voxel(o: vec3<f32>, d: vec3<f32>, t: f32, stepf: vec3<f32>, idims: vec3<i32>) -> vec3<i32> {
    let p = o + d * t + stepf * 1e-4;
    return clamp(vec3<i32>(floor(p)), vec3<i32>(0), idims - vec3<i32>(1));
}

fn face_shade(axis: u32) -> f32 {
    return select(select(0.66, 0.8, axis == 0u), 1.0, axis == 2u);
}

// The direction through pixel (px, py) of a distorted lens: Newton's method, as
// Distortion::invert, with a fixed number of rounds.
fn lens_direction(px: f32, py: f32) -> vec3<f32> {
    let yn = (py - P.lens_f.w) / P.lens_f.y;
    let xn = (px - P.lens_f.z - P.lens_x.y * yn) / P.lens_f.x;
    let k = P.lens_k;
    let k3 = P.lens_x.x;
    var x = xn;
    var y = yn;
    for (var i = 0; i < 6; i = i + 1) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k.x + r2 * (k.y + r2 * k3));
        let slope = k.x + r2 * (2.0 * k.y + r2 * 3.0 * k3);
        let ex = xn - (x * radial + 2.0 * k.z * x * y + k.w * (r2 + 2.0 * x * x));
        let ey = yn - (y * radial + k.z * (r2 + 2.0 * y * y) + 2.0 * k.w * x * y);
        let a = radial + 2.0 * x * x * slope + 2.0 * k.z * y + 6.0 * k.w * x;
        let b = 2.0 * x * y * slope + 2.0 * k.z * x + 2.0 * k.w * y;
        let d = radial + 2.0 * y * y * slope + 6.0 * k.z * y + 2.0 * k.w * x;
        let det = a * d - b * b;
        x = x + (d * ex - b * ey) / det;
        y = y + (a * ey - b * ex) / det;
    }
    return P.lens_r0.xyz * x + P.lens_r1.xyz * y + P.lens_r2.xyz;
}

fn shade_pixel(pos: vec4<f32>) -> FragOut {
    let px = pos.x;
    let py = pos.y;
    let origin = P.origin.xyz + P.ox.xyz * px + P.oy.xyz * py;
    var dir = P.dir0.xyz + P.dx.xyz * px + P.dy.xyz * py;
    if LENS {
        dir = lens_direction(px, py);
    }
    let o = (origin - P.grid_min.xyz) * P.inv_voxel.xyz;
    let d = normalize(dir * P.inv_voxel.xyz);
    var background = P.background;
    if OVERLAY {
        background = textureLoad(camera_image, vec2<i32>(i32(px), i32(py)), 0);
    }
    var out: FragOut;
    out.color = background;
    out.id = 0u;
    let inv = safe_inv(d);
    let h = march(o, d, inv);
    // Shaded by selects too (see the march); a miss keeps the background.
    let t_hit = select(1e30, h.t, h.found);
    var c = palette[h.code].rgb * face_shade(h.axis);
    let p = o + d * h.t - vec3<f32>(h.voxel);
    // Distance to the nearest edge of the face hit: the two coordinates across the hit axis.
    let across = vec3<u32>(h.axis) != vec3<u32>(0u, 1u, 2u);
    let q = select(vec3<f32>(1e9), min(p, vec3<f32>(1.0) - p), across);
    let e = min(min(q.x, q.y), q.z);
    // Edges a fixed number of pixels wide; none once voxels shrink below ~3 pixels, where
    // they would only alias.
    let footprint = length(P.ox.xyz * P.inv_voxel.xyz)
        + length(P.dx.xyz * P.inv_voxel.xyz) / length(dir * P.inv_voxel.xyz) * h.t;
    c = select(c, c * 0.3, footprint < 0.35 && e < max(P.style.y * footprint, 0.02));
    let alpha = select(1.0, P.style.x, OVERLAY);
    out.color = select(background, vec4<f32>(mix(background.rgb, c, alpha), 1.0), h.found);
    let dims = P.dims.xyz;
    let v = vec3<u32>(h.voxel);
    out.id = select(0u, (v.x * dims.y + v.y) * dims.z + v.z + 1u, h.found);
    // The ego box, by selects (see the march).
    let ea = (P.ego_min.xyz - o) * inv;
    let eb = (P.ego_max.xyz - o) * inv;
    let en = min(ea, eb);
    let ef = max(ea, eb);
    // Only from outside: a camera mounted on the ego sees out of it.
    let te0 = max(max(en.x, en.y), en.z);
    let te1 = min(min(ef.x, ef.y), ef.z);
    let ego = P.ego_min.w > 0.5 && te0 > 0.0 && te0 <= te1 && te0 < t_hit;
    let ego_color = vec4<f32>(vec3<f32>(0.55, 1.0, 1.0) * face_shade(argmax3(en)), 1.0);
    out.color = select(out.color, ego_color, ego);
    out.id = select(out.id, 0u, ego);
    return out;
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> FragOut {
    return shade_pixel(pos);
}

// Colour only: interactive frames, where picking is done on the CPU with the same rays.
@fragment
fn fs_color(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    return shade_pixel(pos).color;
}
