//! The procedural street world: objects made of solids, each with a lidarseg class, an optional
//! annotation box and a motion; and the generator that lays out a street from a seed (road with
//! lanes, raised sidewalks with curbs, terrain strips, a parking pad, buildings, walls, fences,
//! trees, poles, signs, barriers, cones, vehicles, pedestrians, cyclists and general objects).

use glam::{DQuat, DVec3};

use super::bvh::Part;
use super::solid::Shape;
use occ3d_core::geometry::Pose;
use occ3d_core::rng::Rng;

/// nuScenes-lidarseg class indices used by the world.
pub mod class {
    pub const ADULT: u8 = 2;
    pub const BARRIER: u8 = 9;
    pub const TRAFFIC_CONE: u8 = 12;
    pub const BICYCLE: u8 = 14;
    pub const BUS: u8 = 16;
    pub const CAR: u8 = 17;
    pub const CONSTRUCTION: u8 = 18;
    pub const MOTORCYCLE: u8 = 21;
    pub const TRAILER: u8 = 22;
    pub const TRUCK: u8 = 23;
    pub const DRIVEABLE: u8 = 24;
    pub const OTHER_FLAT: u8 = 25;
    pub const SIDEWALK: u8 = 26;
    pub const TERRAIN: u8 = 27;
    pub const MANMADE: u8 = 28;
    pub const STATIC_OTHER: u8 = 29;
    pub const VEGETATION: u8 = 30;
    pub const EGO: u8 = 31;
}

/// A solid in its object's frame (x forward along the object, y left, z up, origin on the ground
/// under the object's centre). `swing` marks a limb that swings about `pivot` around the local
/// y axis, with the given phase sign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalPart {
    /// Shape in the object frame.
    pub shape: Shape,
    /// Lidarseg class.
    pub class: u8,
    /// `(pivot, phase sign)` of a swinging limb.
    pub swing: Option<(DVec3, f64)>,
}

/// The 3D box an object is annotated with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Annotation {
    /// nuScenes category name.
    pub category: &'static str,
    /// Attribute name (`vehicle.parked`, `pedestrian.moving`, ...).
    pub attribute: &'static str,
    /// Width, length, height.
    pub size: [f64; 3],
}

/// One object of the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Solids in the object frame.
    pub parts: Vec<LocalPart>,
    /// Pose at time 0 (object -> street frame).
    pub start: Pose,
    /// Constant velocity in the street frame, m/s.
    pub velocity: DVec3,
    /// Annotation box, `None` for stuff and general objects.
    pub annotation: Option<Annotation>,
    /// A dark or glassy surface (see [`super::realism`]): LiDAR returns on it are noisier and
    /// lost more often.
    pub dark: bool,
}

impl Annotation {
    /// Whether `local`, in the frame of the box's centre (x along the length), lies inside it.
    pub fn contains_local(&self, local: DVec3) -> bool {
        local.x.abs() <= self.size[1] / 2.0
            && local.y.abs() <= self.size[0] / 2.0
            && local.z.abs() <= self.size[2] / 2.0
    }
}

impl Object {
    /// The annotation and the street pose of its box's centre at `t` (the box stands on the
    /// object's origin), for an annotated object.
    pub fn box_at(&self, t: f64) -> Option<(Annotation, Pose)> {
        let a = self.annotation?;
        let centre = self.pose(t).compose(&Pose {
            rotation: DQuat::IDENTITY,
            translation: DVec3::new(0.0, 0.0, a.size[2] / 2.0),
        });
        Some((a, centre))
    }

    /// Object -> street pose at time `t` seconds.
    pub fn pose(&self, t: f64) -> Pose {
        Pose {
            rotation: self.start.rotation,
            translation: self.start.translation + self.velocity * t,
        }
    }
}

/// The ego vehicle's path: constant speed along +x with a gentle lateral wave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EgoPath {
    /// Start x, m.
    pub x0: f64,
    /// Lane centre y, m.
    pub y0: f64,
    /// Speed, m/s.
    pub speed: f64,
    /// Lateral wave amplitude, m.
    pub wave: f64,
}

impl EgoPath {
    /// Ego -> street pose at time `t`.
    pub fn pose(&self, t: f64) -> Pose {
        let w = 0.35;
        let y = self.y0 + self.wave * (w * t).sin();
        let dy = self.wave * w * (w * t).cos();
        Pose {
            rotation: DQuat::from_rotation_z(dy.atan2(self.speed)),
            translation: DVec3::new(self.x0 + self.speed * t, y, 0.0),
        }
    }
}

/// The whole world: objects, the ego path and the ego body.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Every object (ego body excluded).
    pub objects: Vec<Object>,
    /// The ego path.
    pub ego: EgoPath,
    /// The ego vehicle's body, in the ego frame.
    pub ego_body: Vec<LocalPart>,
    /// Angular frequency of swinging limbs (rad/s) and their amplitude (rad); 0 = rigid.
    pub swing: (f64, f64),
    /// The stretch of street laid out, street-frame x from and to.
    pub x_range: (f64, f64),
}

pub(super) fn bx(c: [f64; 3], size: [f64; 3], class: u8) -> LocalPart {
    LocalPart {
        shape: Shape::Box {
            center: c.into(),
            half: DVec3::from(size) * 0.5,
            rotation: DQuat::IDENTITY,
        },
        class,
        swing: None,
    }
}

pub(super) fn cyl(c: [f64; 2], z0: f64, r0: f64, r1: f64, h: f64, class: u8) -> LocalPart {
    LocalPart {
        shape: Shape::Frustum {
            base: DVec3::new(c[0], c[1], z0),
            r0,
            r1,
            height: h,
        },
        class,
        swing: None,
    }
}

fn ball(c: [f64; 3], r: f64, rz: f64, class: u8) -> LocalPart {
    LocalPart {
        shape: Shape::Ellipsoid {
            center: c.into(),
            radii: DVec3::new(r, r, rz),
        },
        class,
        swing: None,
    }
}

/// Places `part` (in an object frame) with pose `pose`; swinging limbs first rotate by `angle`
/// about their pivot.
fn place(part: &LocalPart, pose: &Pose, angle: f64) -> Shape {
    match part.swing {
        Some((pivot, _)) => {
            let swing = Pose {
                rotation: DQuat::from_rotation_y(angle),
                translation: pivot - DQuat::from_rotation_y(angle) * pivot,
            };
            part.shape.transformed(&pose.compose(&swing))
        }
        None => part.shape.transformed(pose),
    }
}

impl World {
    /// Every solid at time `t` in the street frame, the ego body included (object index =
    /// `objects.len()` for it).
    pub fn parts_at(&self, t: f64) -> Vec<Part> {
        let (omega, amp) = self.swing;
        let mut out = Vec::new();
        for (i, o) in self.objects.iter().enumerate() {
            let pose = o.pose(t);
            for p in &o.parts {
                let angle = p.swing.map_or(0.0, |(_, s)| s * amp * (omega * t).sin());
                out.push(Part {
                    shape: place(p, &pose, angle),
                    class: p.class,
                    object: i as u32,
                    dark: o.dark,
                });
            }
        }
        let ego = self.ego.pose(t);
        for p in &self.ego_body {
            out.push(Part {
                shape: place(p, &ego, 0.0),
                class: p.class,
                object: self.objects.len() as u32,
                dark: false,
            });
        }
        out
    }

    /// Lays out a street for `seconds` of driving from `seed`.
    pub fn generate(seed: u64, seconds: f64, arm_swing_deg: f64) -> World {
        let mut r = Rng::new(seed ^ 0x5eed_57ee7);
        let ego = EgoPath {
            x0: 0.0,
            y0: -1.75,
            speed: r.range(5.0, 8.0),
            wave: r.range(0.1, 0.4),
        };
        let (x_min, x_max) = (-70.0, ego.speed * seconds + 70.0);
        let mut b = Builder {
            r,
            objects: Vec::new(),
            x_min,
            x_max,
        };
        b.ground();
        b.roadside(1.0);
        b.roadside(-1.0);
        b.traffic(&ego);
        World {
            objects: b.objects,
            ego,
            ego_body: ego_body(),
            swing: (std::f64::consts::TAU * 0.9, arm_swing_deg.to_radians()),
            x_range: (x_min, x_max),
        }
    }
}

/// The ego car: lower body and cabin, rear axle at the origin.
fn ego_body() -> Vec<LocalPart> {
    vec![
        bx([1.35, 0.0, 0.55], [4.7, 1.9, 0.8], class::EGO),
        bx([1.1, 0.0, 1.2], [2.6, 1.7, 0.55], class::EGO),
    ]
}

/// Road and cross-section widths (street frame, y).
/// Four 3.5 m traffic lanes (|y| < 7) and a 2 m parking strip on each side.
pub(super) const ROAD_HALF: f64 = 9.0;
pub(super) const SIDEWALK: f64 = 3.0;
pub(super) const STRIP: f64 = 2.5;

struct Builder {
    r: Rng,
    objects: Vec<Object>,
    x_min: f64,
    x_max: f64,
}

impl Builder {
    fn add(
        &mut self,
        parts: Vec<LocalPart>,
        at: [f64; 3],
        yaw: f64,
        velocity: DVec3,
        annotation: Option<Annotation>,
    ) {
        self.objects.push(Object {
            parts,
            start: Pose {
                rotation: DQuat::from_rotation_z(yaw),
                translation: at.into(),
            },
            velocity,
            annotation,
            dark: false,
        });
    }

    fn stat(&mut self, parts: Vec<LocalPart>) {
        self.add(parts, [0.0; 3], 0.0, DVec3::ZERO, None);
    }

    /// Road, sidewalks (raised 15 cm: the curb is their side), terrain strips and a parking pad.
    fn ground(&mut self) {
        let (x0, x1) = (self.x_min, self.x_max);
        let (cx, len) = ((x0 + x1) / 2.0, x1 - x0);
        self.stat(vec![bx(
            [cx, 0.0, -0.075],
            [len, 2.0 * ROAD_HALF, 0.15],
            class::DRIVEABLE,
        )]);
        for side in [1.0, -1.0] {
            let y = side * (ROAD_HALF + SIDEWALK / 2.0);
            self.stat(vec![bx(
                [cx, y, 0.0],
                [len, SIDEWALK, 0.3],
                class::SIDEWALK,
            )]);
            // Terrain strip with one parking pad (other_flat) cut into it.
            let pad_x = self.r.range(x0 + 30.0, x1 - 30.0);
            let ys = side * (ROAD_HALF + SIDEWALK + STRIP / 2.0);
            let (a, b) = (pad_x - 6.0, pad_x + 6.0);
            self.stat(vec![bx(
                [(x0 + a) / 2.0, ys, -0.05],
                [a - x0, STRIP, 0.2],
                class::TERRAIN,
            )]);
            self.stat(vec![bx(
                [(b + x1) / 2.0, ys, -0.05],
                [x1 - b, STRIP, 0.2],
                class::TERRAIN,
            )]);
            self.stat(vec![bx(
                [pad_x, ys, -0.06],
                [12.0, STRIP, 0.18],
                class::OTHER_FLAT,
            )]);
        }
    }

    /// Buildings, walls, fences, trees, poles, signs and general objects along one side.
    fn roadside(&mut self, side: f64) {
        let front = ROAD_HALF + SIDEWALK + STRIP;
        let mut x = self.x_min;
        let mut slot = 0;
        while x < self.x_max {
            let width = self.r.range(8.0, 24.0);
            let depth = self.r.range(8.0, 16.0);
            let height = self.r.range(4.0, 18.0);
            let setback = self.r.range(0.0, 3.0);
            let yc = side * (front + setback + depth / 2.0);
            // Every street has at least one wall and one fence: the first slot of each side.
            let kind = match slot {
                0 if side > 0.0 => 0,
                0 => 1,
                _ => self.r.below(10),
            };
            slot += 1;
            match kind {
                0 => {
                    // A gap closed by a wall.
                    self.stat(vec![bx(
                        [x + width / 2.0, side * (front + 0.3), 1.1],
                        [width, 0.3, 2.2],
                        class::MANMADE,
                    )]);
                }
                1 => {
                    // A fence in front of a gap.
                    self.stat(vec![bx(
                        [x + width / 2.0, side * (front + 0.2), 0.75],
                        [width, 0.1, 1.5],
                        class::MANMADE,
                    )]);
                }
                2 | 3 => {
                    // An L-shaped building.
                    let wing = self.r.range(4.0, width * 0.6);
                    self.stat(vec![
                        bx(
                            [x + width / 2.0, yc, height / 2.0],
                            [width, depth, height],
                            class::MANMADE,
                        ),
                        bx(
                            [
                                x + wing / 2.0,
                                side * (front + setback + depth + 3.0),
                                height * 0.7 / 2.0,
                            ],
                            [wing, 6.0, height * 0.7],
                            class::MANMADE,
                        ),
                    ]);
                }
                _ => self.stat(vec![bx(
                    [x + width / 2.0, yc, height / 2.0],
                    [width, depth, height],
                    class::MANMADE,
                )]),
            }
            x += width + self.r.range(0.5, 4.0);
        }
        // Trees on the strip.
        let mut x = self.x_min + self.r.range(0.0, 8.0);
        while x < self.x_max {
            let y = side * (ROAD_HALF + SIDEWALK + STRIP / 2.0);
            let h = self.r.range(2.0, 3.5);
            let crown = self.r.range(1.2, 2.4);
            self.stat(vec![
                cyl([x, y], 0.0, 0.2, 0.15, h + 0.3, class::VEGETATION),
                ball(
                    [x, y, h + crown * 0.8],
                    crown,
                    crown * 0.9,
                    class::VEGETATION,
                ),
            ]);
            x += self.r.range(7.0, 16.0);
        }
        // Street lights and signs on the sidewalk edge.
        let mut x = self.x_min + self.r.range(0.0, 10.0);
        let y = side * (ROAD_HALF + 0.6);
        while x < self.x_max {
            if self.r.below(3) == 0 {
                self.stat(vec![
                    cyl([x, y], 0.15, 0.05, 0.05, 2.4, class::MANMADE),
                    bx([x, y, 2.6], [0.1, 0.7, 0.7], class::MANMADE),
                ]);
            } else {
                self.stat(vec![
                    cyl([x, y], 0.15, 0.12, 0.08, 6.0, class::MANMADE),
                    bx([x, y - side * 0.6, 6.1], [0.3, 1.4, 0.15], class::MANMADE),
                ]);
            }
            x += self.r.range(14.0, 24.0);
        }
        self.general_objects(side);
    }

    /// Trash bins, a shopping cart, a board and a banner: class `static.other`, no boxes.
    fn general_objects(&mut self, side: f64) {
        let y = side * (ROAD_HALF + SIDEWALK - 0.35);
        let mut x = self.x_min + self.r.range(5.0, 15.0);
        let mut spot = 0;
        while x < self.x_max {
            // Bins, a cart and a board in turn, so that every street has each.
            spot += 1;
            match spot % 4 {
                0 | 1 => self.stat(vec![bx([x, y, 0.65], [0.6, 0.6, 1.0], class::STATIC_OTHER)]),
                2 => self.stat(vec![
                    bx([x, y, 0.6], [0.9, 0.55, 0.5], class::STATIC_OTHER),
                    bx([x - 0.45, y, 1.05], [0.1, 0.55, 0.1], class::STATIC_OTHER),
                    bx([x, y, 0.25], [0.8, 0.5, 0.1], class::STATIC_OTHER),
                ]),
                _ => self.stat(vec![
                    bx([x, y, 0.8], [1.2, 0.1, 0.8], class::STATIC_OTHER),
                    bx([x - 0.5, y, 0.3], [0.1, 0.1, 0.3], class::STATIC_OTHER),
                    bx([x + 0.5, y, 0.3], [0.1, 0.1, 0.3], class::STATIC_OTHER),
                ]),
            }
            x += self.r.range(10.0, 25.0);
        }
        // One banner across two poles over the sidewalk.
        let bx_ = self.r.range(self.x_min + 20.0, self.x_max - 20.0);
        let yb = side * (ROAD_HALF + SIDEWALK + STRIP / 2.0);
        self.stat(vec![
            cyl([bx_ - 1.6, yb], 0.15, 0.05, 0.05, 3.2, class::STATIC_OTHER),
            cyl([bx_ + 1.6, yb], 0.15, 0.05, 0.05, 3.2, class::STATIC_OTHER),
            bx([bx_, yb, 2.8], [3.1, 0.1, 0.9], class::STATIC_OTHER),
        ]);
    }

    fn annotated(
        &mut self,
        parts: Vec<LocalPart>,
        at: [f64; 2],
        yaw: f64,
        speed: f64,
        ann: Annotation,
    ) {
        let v = DVec3::new(yaw.cos(), yaw.sin(), 0.0) * speed;
        self.add(parts, [at[0], at[1], 0.0], yaw, v, Some(ann));
    }

    /// Vehicles, pedestrians, cyclists, barriers and cones.
    fn traffic(&mut self, ego: &EgoPath) {
        let span = self.x_max - self.x_min;
        // A construction zone: trailer, construction vehicle with its arm sticking out of its box,
        // barriers and cones.
        let zx = self
            .r
            .range(self.x_min + 0.3 * span, self.x_max - 0.3 * span);
        let zs = if self.r.below(2) == 0 { 1.0 } else { -1.0 };
        self.annotated(
            trailer(),
            [zx - 14.0, zs * (ROAD_HALF + 1.5)],
            0.0,
            0.0,
            ann("vehicle.trailer", "vehicle.parked", [2.5, 8.0, 3.2]),
        );
        self.annotated(
            construction_vehicle(),
            [zx, zs * (ROAD_HALF + 2.0)],
            0.0,
            0.0,
            ann("vehicle.construction", "vehicle.parked", [2.6, 5.5, 2.8]),
        );
        let mut x = self.x_min + 5.0;
        // Parked cars on both lane edges, a parked motorcycle now and then.
        while x < self.x_max - 5.0 {
            for side in [1.0, -1.0] {
                let in_zone = side == zs && (x - zx).abs() < 24.0;
                if in_zone {
                    continue;
                }
                // The first parking spot on the left holds a motorcycle.
                let first_spot = x == self.x_min + 5.0 && side > 0.0;
                if !first_spot && self.r.below(3) > 0 {
                    let (l, w) = (self.r.range(4.0, 4.8), self.r.range(1.7, 1.95));
                    let yaw = if side > 0.0 {
                        std::f64::consts::PI
                    } else {
                        0.0
                    };
                    let at = [x + self.r.range(-1.0, 1.0), side * 8.0];
                    self.annotated(
                        car(l, w),
                        at,
                        yaw,
                        0.0,
                        ann("vehicle.car", "vehicle.parked", [w, l, 1.6]),
                    );
                } else if first_spot || self.r.below(2) == 0 {
                    self.annotated(
                        motorcycle(),
                        [x, side * 8.0],
                        0.3 * side,
                        0.0,
                        ann("vehicle.motorcycle", "cycle.without_rider", [0.8, 2.1, 1.3]),
                    );
                }
            }
            x += self.r.range(6.0, 11.0);
        }
        // Moving vehicles in the lanes; opposite traffic drives toward -x.
        let kinds = [
            ("vehicle.car", 5),
            ("vehicle.truck", 1),
            ("vehicle.bus.rigid", 1),
        ];
        for lane in [1.75, -5.25, 5.25] {
            let dir = if lane > 0.0 { -1.0 } else { 1.0 };
            let mut x = self.x_min + self.r.range(0.0, 15.0);
            let mut first = true;
            while x < self.x_max {
                // Every street has a truck and a bus near the ego: the first vehicles of the outer
                // lanes past 10 m ahead of its start.
                let forced = first && x > ego.x0 + 10.0;
                let pick = match (forced, lane) {
                    (true, -5.25) => 5,
                    (true, 5.25) => 6,
                    _ => self.r.below(7),
                };
                first &= !forced;
                let (cat, _) = if pick < 5 {
                    kinds[0]
                } else if pick == 5 {
                    kinds[1]
                } else {
                    kinds[2]
                };
                let speed = self.r.range(4.0, 10.0);
                // Keep clear of the ego's own lane at the start.
                if (lane - ego.y0).abs() < 1.0 && (x - ego.x0).abs() < 15.0 {
                    x += 20.0;
                    continue;
                }
                let yaw = if dir > 0.0 { 0.0 } else { std::f64::consts::PI };
                let (parts, size) = match cat {
                    "vehicle.truck" => (truck(), [2.5, 8.0, 3.4]),
                    "vehicle.bus.rigid" => (bus(), [2.6, 11.5, 3.3]),
                    _ => (car(4.5, 1.85), [1.85, 4.5, 1.6]),
                };
                self.annotated(
                    parts,
                    [x, lane],
                    yaw,
                    speed,
                    ann(cat, "vehicle.moving", size),
                );
                x += self.r.range(18.0, 40.0);
            }
        }
        for i in 0..5 {
            let bxp = zx - 6.0 + i as f64 * 2.1;
            self.annotated(
                vec![bx([0.0, 0.0, 0.4], [2.0, 0.5, 0.8], class::BARRIER)],
                [bxp, zs * (ROAD_HALF - 0.4)],
                0.0,
                0.0,
                ann("movable_object.barrier", "", [0.5, 2.0, 0.8]),
            );
        }
        for i in 0..6 {
            let cx = zx + 5.0 + i as f64 * 1.6;
            self.annotated(
                vec![cyl([0.0, 0.0], 0.0, 0.18, 0.03, 0.7, class::TRAFFIC_CONE)],
                [cx, zs * (ROAD_HALF - 0.6)],
                0.0,
                0.0,
                ann("movable_object.trafficcone", "", [0.36, 0.36, 0.7]),
            );
        }
        // Pedestrians walking on the sidewalks, cyclists at the road edge.
        for side in [1.0, -1.0] {
            let n = 3 + self.r.below(4);
            for _ in 0..n {
                let x = self.r.range(self.x_min + 10.0, self.x_max - 10.0);
                let dir = if self.r.below(2) == 0 {
                    0.0
                } else {
                    std::f64::consts::PI
                };
                let y = side * (ROAD_HALF + self.r.range(1.1, 2.0));
                let speed = self.r.range(1.0, 1.6);
                self.annotated(
                    pedestrian(),
                    [x, y],
                    dir,
                    speed,
                    ann(
                        "human.pedestrian.adult",
                        "pedestrian.moving",
                        [0.7, 0.7, 1.8],
                    ),
                );
            }
            let x = self.r.range(self.x_min + 10.0, self.x_max - 10.0);
            let yaw = if side > 0.0 {
                std::f64::consts::PI
            } else {
                0.0
            };
            let speed = self.r.range(3.0, 5.0);
            self.annotated(
                cyclist(),
                [x, side * 6.6],
                yaw,
                speed,
                ann("vehicle.bicycle", "cycle.with_rider", [0.7, 1.8, 1.8]),
            );
        }
    }
}

fn ann(category: &'static str, attribute: &'static str, size: [f64; 3]) -> Annotation {
    Annotation {
        category,
        attribute,
        size,
    }
}

pub(super) fn car(l: f64, w: f64) -> Vec<LocalPart> {
    vec![
        bx([0.0, 0.0, 0.55], [l, w, 0.75], class::CAR),
        bx([-0.2, 0.0, 1.2], [l * 0.55, w * 0.9, 0.55], class::CAR),
    ]
}

fn truck() -> Vec<LocalPart> {
    vec![
        bx([2.9, 0.0, 1.5], [2.0, 2.4, 2.6], class::TRUCK),
        bx([-1.0, 0.0, 1.85], [5.8, 2.5, 3.1], class::TRUCK),
    ]
}

fn bus() -> Vec<LocalPart> {
    vec![bx([0.0, 0.0, 1.75], [11.5, 2.6, 3.0], class::BUS)]
}

fn trailer() -> Vec<LocalPart> {
    vec![bx([0.0, 0.0, 1.85], [8.0, 2.5, 2.7], class::TRAILER)]
}

/// Body inside its annotation box, and an arm that reaches 3 m beyond the box's front.
fn construction_vehicle() -> Vec<LocalPart> {
    let arm = LocalPart {
        shape: Shape::Box {
            center: DVec3::new(3.6, 0.0, 2.6),
            half: DVec3::new(2.4, 0.2, 0.2),
            rotation: DQuat::from_rotation_y(0.35),
        },
        class: class::CONSTRUCTION,
        swing: None,
    };
    vec![
        bx([0.0, 0.0, 0.9], [5.5, 2.6, 1.4], class::CONSTRUCTION),
        bx([-0.5, 0.0, 2.1], [2.2, 2.2, 1.0], class::CONSTRUCTION),
        arm,
    ]
}

fn motorcycle() -> Vec<LocalPart> {
    vec![bx([0.0, 0.0, 0.6], [2.0, 0.6, 0.9], class::MOTORCYCLE)]
}

/// Legs, torso, head and two arms that swing (non-rigid motion) about the shoulders.
pub(super) fn pedestrian() -> Vec<LocalPart> {
    let arm = |y: f64, phase: f64| LocalPart {
        shape: Shape::Box {
            center: DVec3::new(0.0, y, 1.15),
            half: DVec3::new(0.06, 0.06, 0.3),
            rotation: DQuat::IDENTITY,
        },
        class: class::ADULT,
        swing: Some((DVec3::new(0.0, y, 1.45), phase)),
    };
    vec![
        bx([0.0, 0.1, 0.42], [0.18, 0.14, 0.84], class::ADULT),
        bx([0.0, -0.1, 0.42], [0.18, 0.14, 0.84], class::ADULT),
        bx([0.0, 0.0, 1.15], [0.26, 0.42, 0.65], class::ADULT),
        ball([0.0, 0.0, 1.62], 0.12, 0.14, class::ADULT),
        arm(0.28, 1.0),
        arm(-0.28, -1.0),
    ]
}

/// A bicycle and its rider; nuScenes boxes and labels the rider with the bicycle.
pub(super) fn cyclist() -> Vec<LocalPart> {
    vec![
        bx([0.0, 0.0, 0.5], [1.7, 0.12, 0.6], class::BICYCLE),
        bx([-0.1, 0.0, 1.2], [0.35, 0.4, 0.7], class::BICYCLE),
        ball([0.0, 0.0, 1.68], 0.12, 0.14, class::BICYCLE),
    ]
}
