//! `/fleet/markers`: the fleet as RViz and Foxglove draw it, one
//! `visualization_msgs/MarkerArray` per epoch, in the `map` frame and in
//! metres: each UAV (a sphere at its altitude, its name above it), its
//! coverage disk on the ground, its track so far, and the users, each
//! coloured as the UAV serving it (grey when unserved).

use crate::env::Status;
use crate::model::Point as ModelPoint;
use crate::ros::msg::{ColorRGBA, Header, Marker, MarkerArray, Point, Pose, Quaternion, Vector3};

/// One colour per UAV, by index (wrapping).
const PALETTE: [(f32, f32, f32); 8] = [
    (0.12, 0.47, 0.71),
    (1.00, 0.50, 0.05),
    (0.17, 0.63, 0.17),
    (0.84, 0.15, 0.16),
    (0.58, 0.40, 0.74),
    (0.55, 0.34, 0.29),
    (0.89, 0.47, 0.76),
    (0.09, 0.75, 0.81),
];
/// An unserved user, a UAV out of service.
const GREY: ColorRGBA = ColorRGBA {
    r: 0.6,
    g: 0.6,
    b: 0.6,
    a: 1.0,
};

/// UAV `k`'s colour at opacity `a`.
pub fn colour(k: usize, a: f32) -> ColorRGBA {
    let (r, g, b) = PALETTE[k % PALETTE.len()];
    ColorRGBA { r, g, b, a }
}

/// One UAV as the markers show it.
#[derive(Debug, Clone)]
pub struct UavView<'a> {
    /// Its name.
    pub name: &'a str,
    /// Where it is (units) and its altitude (units).
    pub pos: ModelPoint,
    /// Its altitude, units.
    pub altitude: f64,
    /// Its status.
    pub status: Status,
    /// Its positions so far, units, oldest first.
    pub track: &'a [ModelPoint],
}

/// What one epoch's markers are made from.
#[derive(Debug, Clone)]
pub struct Scene<'a> {
    /// Frame and stamp of every marker.
    pub header: Header,
    /// Metres per unit.
    pub unit_m: f64,
    /// The coverage radius at the serving altitude, units.
    pub coverage: f64,
    /// The UAVs, scenario order.
    pub uavs: Vec<UavView<'a>>,
    /// The users, units.
    pub users: &'a [ModelPoint],
    /// Each user's serving UAV (scenario index), if any.
    pub association: &'a [Option<usize>],
}

/// A point of the area (units) on the ground, metres.
fn on_ground(p: ModelPoint, unit_m: f64) -> Point {
    Point {
        x: p.x * unit_m,
        y: p.y * unit_m,
        z: 0.0,
    }
}

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position: Point { x, y, z },
        orientation: Quaternion::IDENTITY,
    }
}

impl Scene<'_> {
    fn marker(&self, ns: &str, id: usize, kind: i32) -> Marker {
        Marker {
            header: self.header.clone(),
            ns: ns.to_string(),
            id: id as i32,
            kind,
            action: Marker::ADD,
            pose: at(0.0, 0.0, 0.0),
            ..Marker::default()
        }
    }

    /// The epoch's markers: per UAV a sphere (`uavs`), a label (`labels`),
    /// a coverage disk while serving (`coverage`; transparent otherwise)
    /// and a track (`tracks`); one `POINTS` marker of every user (`users`).
    pub fn markers(&self) -> MarkerArray {
        let m = self.unit_m;
        let mut out = Vec::with_capacity(4 * self.uavs.len() + 1);
        for (k, u) in self.uavs.iter().enumerate() {
            let flying = u.status.is_flying();
            let (x, y, z) = (u.pos.x * m, u.pos.y * m, u.altitude * m);
            let mut body = self.marker("uavs", k, Marker::SPHERE);
            body.pose = at(x, y, z);
            body.scale = Vector3 {
                x: 0.4 * m,
                y: 0.4 * m,
                z: 0.4 * m,
            };
            body.color = if flying { colour(k, 1.0) } else { GREY };
            out.push(body);
            let mut label = self.marker("labels", k, Marker::TEXT_VIEW_FACING);
            label.pose = at(x, y, z + 0.6 * m);
            label.scale.z = 0.4 * m;
            label.color = body_text();
            label.text = format!("{} ({})", u.name, status_word(u.status));
            out.push(label);
            let mut disk = self.marker("coverage", k, Marker::CYLINDER);
            disk.pose = at(x, y, 0.0);
            disk.scale = Vector3 {
                x: 2.0 * self.coverage * m,
                y: 2.0 * self.coverage * m,
                z: 0.02 * m,
            };
            let serving = u.status == Status::Serving;
            disk.color = colour(k, if serving { 0.2 } else { 0.0 });
            out.push(disk);
            let mut track = self.marker("tracks", k, Marker::LINE_STRIP);
            track.scale.x = 0.05 * m;
            track.color = colour(k, 0.8);
            track.points = u.track.iter().map(|&p| on_ground(p, m)).collect();
            out.push(track);
        }
        let mut users = self.marker("users", 0, Marker::POINTS);
        users.scale = Vector3 {
            x: 0.08 * m,
            y: 0.08 * m,
            z: 0.0,
        };
        users.color = GREY;
        users.points = self.users.iter().map(|&p| on_ground(p, m)).collect();
        users.colors = (0..self.users.len())
            .map(|i| match self.association.get(i).copied().flatten() {
                Some(k) => colour(k, 1.0),
                None => GREY,
            })
            .collect();
        out.push(users);
        MarkerArray { markers: out }
    }
}

fn body_text() -> ColorRGBA {
    ColorRGBA {
        r: 0.1,
        g: 0.1,
        b: 0.1,
        a: 1.0,
    }
}

fn status_word(s: Status) -> String {
    format!("{s:?}").to_lowercase()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::msg::Time;

    #[test]
    fn users_take_the_colour_of_the_uav_serving_them() {
        let track = [ModelPoint::new(1.0, 1.0), ModelPoint::new(2.0, 1.0)];
        let users = [ModelPoint::new(2.0, 1.5), ModelPoint::new(9.0, 9.0)];
        let assoc = [Some(1), None];
        let view = |name, status| UavView {
            name,
            pos: ModelPoint::new(2.0, 1.0),
            altitude: 3.0,
            status,
            track: &track,
        };
        let scene = Scene {
            header: Header::map(Time::from_secs(10.0)),
            unit_m: 100.0,
            coverage: 1.5,
            uavs: vec![view("uav1", Status::Quit), view("uav2", Status::Serving)],
            users: &users,
            association: &assoc,
        };
        let a = scene.markers();
        assert_eq!(a.markers.len(), 9);
        let users = a.markers.iter().find(|m| m.ns == "users").unwrap();
        assert_eq!(users.points.len(), 2);
        assert_eq!(users.colors, vec![colour(1, 1.0), GREY]);
        let disk = |k: i32| {
            a.markers
                .iter()
                .find(|m| m.ns == "coverage" && m.id == k)
                .unwrap()
        };
        assert_eq!(disk(1).scale.x, 300.0);
        assert_eq!(disk(0).color.a, 0.0, "a quit UAV covers nothing");
        let body = a
            .markers
            .iter()
            .find(|m| m.ns == "uavs" && m.id == 1)
            .unwrap();
        assert_eq!(body.pose.position.z, 300.0);
        let track = a
            .markers
            .iter()
            .find(|m| m.ns == "tracks" && m.id == 0)
            .unwrap();
        assert_eq!(track.points.len(), 2);
        assert_eq!(track.points[1].x, 200.0);
    }
}
