// Voxel ray marching: each pixel's ray (an affine function of the pixel, see render/view.rs, or
// bent by a dataset camera's lens distortion) is
// traversed Amanatides-Woo style through a 4^3 brick table, skipping empty bricks, then voxel by
// voxel inside occupied ones; the first non-empty display code is shaded per face with thin dark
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
    // A distorted lens (lens_x.z = 1): k1, k2, p1, p2; fx, fy, cx, cy; k3, skew; and the
    // camera -> ego rotation's columns. The direction is then R (undistort(K^-1 pixel), 1).
    lens_k: vec4<f32>,
    lens_f: vec4<f32>,
    lens_x: vec4<f32>,
    lens_r0: vec4<f32>,
    lens_r1: vec4<f32>,
    lens_r2: vec4<f32>,
};

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var brick_table: texture_3d<u32>;
@group(0) @binding(2) var brick_pool: texture_3d<u32>;
// The palette lives in a uniform block: llvmpipe pays for texture fetches even in branches no
// pixel of a SIMD group takes.
@group(0) @binding(3) var<uniform> palette: array<vec4<f32>, 256>;
@group(0) @binding(4) var camera_image: texture_2d<f32>;

// Pipeline constants: whether a camera image lies under the voxels. A constant rather than a
// uniform so that pipelines without an image carry no texture fetch at all.
override OVERLAY: bool = false;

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
    if P.lens_x.z > 0.5 {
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

fn argmax3(v: vec3<f32>) -> u32 {
    if v.x > v.y && v.x > v.z {
        return 0u;
    }
    if v.y > v.z {
        return 1u;
    }
    return 2u;
}

struct Hit {
    found: bool,
    t: f32,
    axis: u32,
    voxel: vec3<i32>,
    code: u32,
};

fn march(o: vec3<f32>, d: vec3<f32>) -> Hit {
    var hit = Hit(false, 0.0, 2u, vec3<i32>(0), 0u);
    let dims = vec3<f32>(P.dims.xyz);
    let inv = safe_inv(d);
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
    let tdelta = abs(inv);
    let idims = vec3<i32>(P.dims.xyz);
    var t = t0;
    var axis = argmax3(near);
    var restart = true;
    var cur = vec3<i32>(0);
    var tmax = vec3<f32>(0.0);
    let limit = 4u * (P.dims.x + P.dims.y + P.dims.z) + 64u;
    // The brick table is read once per brick entered, not per voxel.
    var brick = vec3<u32>(0xffffffffu);
    var id = 0u;
    for (var i = 0u; i < limit; i = i + 1u) {
        if restart {
            // (Re)start the traversal at parameter t, nudged into the voxel being entered.
            let p = o + d * t + stepf * 1e-4;
            cur = clamp(vec3<i32>(floor(p)), vec3<i32>(0), idims - vec3<i32>(1));
            let bound = vec3<f32>(cur) + select(vec3<f32>(0.0), vec3<f32>(1.0), step > vec3<i32>(0));
            tmax = (bound - o) * inv;
            restart = false;
        }
        let b = vec3<u32>(cur) / BRICK;
        if any(b != brick) {
            brick = b;
            id = textureLoad(brick_table, brick, 0).r;
        }
        if id == 0u {
            // Jump to where the ray leaves this empty brick.
            let lo = vec3<f32>(brick * BRICK);
            let bound = lo + select(vec3<f32>(0.0), vec3<f32>(f32(BRICK)), step > vec3<i32>(0));
            let te = (bound - o) * inv;
            let em = first_axis(te);
            let exit_axis = select(select(2u, 1u, em.y), 0u, em.x);
            let texit = min(min(te.x, te.y), te.z);
            if texit >= t1 {
                return hit;
            }
            t = texit;
            axis = exit_axis;
            restart = true;
            continue;
        }
        let code = code_at(id - 1u, vec3<u32>(cur) % BRICK);
        if code != 0u {
            hit = Hit(true, t, axis, cur, code);
            return hit;
        }
        // Step along the axis whose face comes first, with lane-wise selects rather than
        // dynamic vector indexing (which CPU rasterisers scalarise).
        let m = first_axis(tmax);
        axis = select(select(2u, 1u, m.y), 0u, m.x);
        t = min(min(tmax.x, tmax.y), tmax.z);
        if t > t1 {
            return hit;
        }
        cur = cur + select(vec3<i32>(0), step, m);
        tmax = tmax + select(vec3<f32>(0.0), tdelta, m);
        if any(cur < vec3<i32>(0)) || any(cur >= idims) {
            return hit;
        }
    }
    return hit;
}

fn face_shade(axis: u32) -> f32 {
    if axis == 2u {
        return 1.0;
    }
    if axis == 0u {
        return 0.8;
    }
    return 0.66;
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
    if P.lens_x.z > 0.5 {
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
    let h = march(o, d);
    var t_hit = 1e30;
    if h.found {
        t_hit = h.t;
        var c = palette[h.code].rgb * face_shade(h.axis);
        let p = o + d * h.t - vec3<f32>(h.voxel);
        let a = (h.axis + 1u) % 3u;
        let b = (h.axis + 2u) % 3u;
        let e = min(min(p[a], 1.0 - p[a]), min(p[b], 1.0 - p[b]));
        // Edges a fixed number of pixels wide; none once voxels shrink below ~3 pixels, where
        // they would only alias.
        let footprint = length(P.ox.xyz * P.inv_voxel.xyz)
            + length(P.dx.xyz * P.inv_voxel.xyz) / length(dir * P.inv_voxel.xyz) * h.t;
        if footprint < 0.35 && e < max(P.style.y * footprint, 0.02) {
            c = c * 0.3;
        }
        let alpha = select(1.0, P.style.x, OVERLAY);
        out.color = vec4<f32>(mix(background.rgb, c, alpha), 1.0);
        let dims = P.dims.xyz;
        let v = vec3<u32>(h.voxel);
        out.id = (v.x * dims.y + v.y) * dims.z + v.z + 1u;
    }
    if P.ego_min.w > 0.5 {
        let inv = safe_inv(d);
        let ea = (P.ego_min.xyz - o) * inv;
        let eb = (P.ego_max.xyz - o) * inv;
        let en = min(ea, eb);
        let ef = max(ea, eb);
        // Only from outside: a camera mounted on the ego sees out of it.
        let te0 = max(max(en.x, en.y), en.z);
        let te1 = min(min(ef.x, ef.y), ef.z);
        if te0 > 0.0 && te0 <= te1 && te0 < t_hit {
            let shade = face_shade(argmax3(en));
            out.color = vec4<f32>(vec3<f32>(0.55, 1.0, 1.0) * shade, 1.0);
            out.id = 0u;
        }
    }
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
