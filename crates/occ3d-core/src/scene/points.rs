//! A LiDAR return as every dataset reader gives it: position, intensity and beam, in the
//! sensor's frame.

/// One LiDAR return in the sensor frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LidarPoint {
    /// Position in metres.
    pub xyz: [f32; 3],
    /// Return intensity.
    pub intensity: f32,
    /// Beam (ring) index.
    pub ring: f32,
}
