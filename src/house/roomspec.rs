//! Room specs (house types): trees of meta rooms and leaf rooms with relative area ratios, as
//! in ProcTHOR's `room_specs.py`. The tree sets which rooms are grown together and which pairs
//! get doors. The ProcTHOR-10K sampler's 16 specs (weights sum to 22) are reproduced with our
//! own trees of the same leaf counts; the RoboTHOR-like family has 2–5-room apartments.

use rand::Rng;

use super::config::{layout_name, HouseError};
use super::spec::{LayoutFamily, RoomType};

/// A node of a room-spec tree.
#[derive(Debug, Clone, PartialEq)]
pub enum SpecNode {
    /// A room.
    Leaf {
        /// Relative area among its siblings.
        ratio: f64,
        /// Room type.
        room_type: RoomType,
        /// Prefer a single door: tried last when linking sibling groups (bathrooms).
        avoid_doors: bool,
    },
    /// A group of rooms grown together inside a shared region.
    Meta {
        /// Relative area among its siblings.
        ratio: f64,
        /// Children.
        children: Vec<SpecNode>,
    },
}

impl SpecNode {
    /// Relative area.
    pub fn ratio(&self) -> f64 {
        match self {
            SpecNode::Leaf { ratio, .. } | SpecNode::Meta { ratio, .. } => *ratio,
        }
    }

    /// Number of leaves below (1 for a leaf).
    pub fn leaf_count(&self) -> usize {
        match self {
            SpecNode::Leaf { .. } => 1,
            SpecNode::Meta { children, .. } => children.iter().map(SpecNode::leaf_count).sum(),
        }
    }
}

/// A weighted house type.
#[derive(Debug, Clone, PartialEq)]
pub struct RoomSpec {
    /// Name recorded in `HouseSpec::room_spec`.
    pub name: &'static str,
    /// Sampling weight.
    pub weight: f64,
    /// Top-level nodes.
    pub nodes: Vec<SpecNode>,
    /// Fixed interior-boundary size in cells `[[x_lo, x_hi], [y_lo, y_hi]]`, if any.
    pub dims: Option<[[usize; 2]; 2]>,
}

impl RoomSpec {
    /// Number of rooms.
    pub fn room_count(&self) -> usize {
        self.nodes.iter().map(SpecNode::leaf_count).sum()
    }

    /// Leaves in depth-first order (room id = position + 1): type and avoid-doors flag.
    pub fn leaves(&self) -> Vec<(RoomType, bool)> {
        fn walk(n: &SpecNode, out: &mut Vec<(RoomType, bool)>) {
            match n {
                SpecNode::Leaf {
                    room_type,
                    avoid_doors,
                    ..
                } => out.push((*room_type, *avoid_doors)),
                SpecNode::Meta { children, .. } => children.iter().for_each(|c| walk(c, out)),
            }
        }
        let mut out = Vec::new();
        self.nodes.iter().for_each(|n| walk(n, &mut out));
        out
    }
}

fn leaf(ratio: f64, room_type: RoomType) -> SpecNode {
    SpecNode::Leaf {
        ratio,
        room_type,
        avoid_doors: false,
    }
}

fn bath(ratio: f64) -> SpecNode {
    SpecNode::Leaf {
        ratio,
        room_type: RoomType::Bathroom,
        avoid_doors: true,
    }
}

fn meta(ratio: f64, children: Vec<SpecNode>) -> SpecNode {
    SpecNode::Meta { ratio, children }
}

fn spec(name: &'static str, weight: f64, nodes: Vec<SpecNode>) -> RoomSpec {
    RoomSpec {
        name,
        weight,
        nodes,
        dims: None,
    }
}

/// The room specs of a layout family.
pub fn room_specs(layout: LayoutFamily) -> Vec<RoomSpec> {
    use RoomType::{Bedroom as B, Kitchen as K, LivingRoom as L};
    let kl = |r: f64| meta(r, vec![leaf(1.0, K), leaf(1.0, L)]);
    let bed_bath = |r: f64| meta(r, vec![leaf(3.0, B), bath(1.0)]);
    match layout {
        LayoutFamily::Procthor => vec![
            RoomSpec {
                dims: Some([[13, 16], [5, 8]]),
                ..spec(
                    "8-room-3-bed",
                    1.0,
                    vec![
                        meta(3.0, vec![leaf(1.0, K), leaf(2.0, L), leaf(1.0, L)]),
                        bed_bath(2.0),
                        bed_bath(2.0),
                        leaf(1.0, B),
                    ],
                )
            },
            spec(
                "7-room-3-bed",
                1.0,
                vec![
                    meta(3.0, vec![leaf(1.0, K), leaf(2.0, L), leaf(1.0, L)]),
                    bed_bath(2.0),
                    leaf(1.5, B),
                    leaf(1.5, B),
                ],
            ),
            spec(
                "12-room-3-bed",
                1.0,
                vec![
                    meta(3.0, vec![leaf(1.0, K), leaf(2.0, L), leaf(1.0, L)]),
                    leaf(1.0, L),
                    bed_bath(2.0),
                    bed_bath(2.0),
                    bed_bath(2.0),
                ],
            ),
            spec(
                "12-room",
                1.0,
                vec![
                    kl(2.0),
                    bed_bath(2.0),
                    bed_bath(2.0),
                    bed_bath(2.0),
                    bed_bath(2.0),
                ],
            ),
            spec("4-room", 5.0, vec![kl(2.0), bed_bath(2.0)]),
            spec(
                "2-bed-1-bath",
                1.0,
                vec![
                    kl(2.0),
                    meta(2.0, vec![leaf(2.0, B), leaf(2.0, B), bath(1.0)]),
                ],
            ),
            spec(
                "5-room",
                1.0,
                vec![
                    meta(2.0, vec![leaf(1.0, K), leaf(2.0, L)]),
                    bed_bath(2.0),
                    bath(0.5),
                ],
            ),
            spec(
                "2-bed-2-bath",
                1.0,
                vec![kl(2.0), bed_bath(2.0), bed_bath(2.0)],
            ),
            spec(
                "kitchen-living-bedroom-room",
                1.0,
                vec![kl(2.0), leaf(1.0, B)],
            ),
            spec(
                "kitchen-living-bedroom-room2",
                1.0,
                vec![meta(2.0, vec![leaf(1.0, K), leaf(2.0, L)]), leaf(1.5, B)],
            ),
            spec("bedroom-bathroom", 2.0, vec![leaf(3.0, B), bath(1.0)]),
            spec("kitchen-living-room", 2.0, vec![leaf(1.0, K), leaf(1.0, L)]),
            spec("kitchen", 1.0, vec![leaf(1.0, K)]),
            spec("living-room", 1.0, vec![leaf(1.0, L)]),
            spec("bedroom", 1.0, vec![leaf(1.0, B)]),
            spec("bathroom", 1.0, vec![bath(1.0)]),
        ],
        LayoutFamily::RobothorLike => vec![
            spec("studio-bath", 2.0, vec![leaf(3.0, L), bath(1.0)]),
            spec("kitchen-living", 1.0, vec![leaf(1.0, K), leaf(2.0, L)]),
            spec("bedroom-bathroom", 1.0, vec![leaf(3.0, B), bath(1.0)]),
            spec("apartment-3", 2.0, vec![kl(3.0), bath(1.0)]),
            spec(
                "apartment-3-bed",
                2.0,
                vec![meta(2.0, vec![leaf(1.0, K), leaf(2.0, L)]), leaf(1.0, B)],
            ),
            spec("apartment-4", 3.0, vec![kl(2.0), bed_bath(2.0)]),
            spec(
                "apartment-5",
                2.0,
                vec![
                    meta(3.0, vec![leaf(1.0, K), leaf(2.0, L)]),
                    bed_bath(2.0),
                    leaf(1.5, B),
                ],
            ),
            spec(
                "apartment-5-2bath",
                1.0,
                vec![kl(2.0), bed_bath(2.0), bath(0.5)],
            ),
        ],
    }
}

/// Draws a room spec of `layout` with `rooms_min..=rooms_max` rooms, weighted.
///
/// # Errors
/// [`HouseError::NoRoomSpec`] if none has a room count in the range.
pub fn sample_room_spec(
    layout: LayoutFamily,
    rooms_min: u32,
    rooms_max: u32,
    rng: &mut impl Rng,
) -> Result<RoomSpec, HouseError> {
    let fits: Vec<RoomSpec> = room_specs(layout)
        .into_iter()
        .filter(|s| (rooms_min as usize..=rooms_max as usize).contains(&s.room_count()))
        .collect();
    let total: f64 = fits.iter().map(|s| s.weight).sum();
    let mut u = rng.random::<f64>() * total;
    for s in &fits {
        if u < s.weight {
            return Ok(s.clone());
        }
        u -= s.weight;
    }
    fits.last().cloned().ok_or(HouseError::NoRoomSpec {
        layout: layout_name(layout),
        rooms_min,
        rooms_max,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn procthor_specs_match_the_10k_sampler_distribution() {
        let specs = room_specs(LayoutFamily::Procthor);
        assert_eq!(specs.len(), 16);
        let total: f64 = specs.iter().map(|s| s.weight).sum();
        assert_eq!(total, 22.0);
        // weight per room count: 1: 4, 2: 4, 3: 2, 4: 5, 5: 2, 6: 1, 7: 1, 8: 1, 10: 2
        let mut per = [0.0; 11];
        for s in &specs {
            per[s.room_count()] += s.weight;
        }
        assert_eq!(per, [0.0, 4.0, 4.0, 2.0, 5.0, 2.0, 1.0, 1.0, 1.0, 0.0, 2.0]);
        let four = specs
            .iter()
            .find(|s| s.name == "4-room")
            .map(RoomSpec::leaves);
        assert_eq!(
            four,
            Some(vec![
                (RoomType::Kitchen, false),
                (RoomType::LivingRoom, false),
                (RoomType::Bedroom, false),
                (RoomType::Bathroom, true)
            ])
        );
    }

    #[test]
    fn robothor_like_specs_have_two_to_five_rooms() {
        for s in room_specs(LayoutFamily::RobothorLike) {
            assert!((2..=5).contains(&s.room_count()), "{}", s.name);
        }
    }

    #[test]
    fn sampling_respects_the_range_and_errors_when_empty() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..200 {
            let s = sample_room_spec(LayoutFamily::Procthor, 3, 5, &mut rng);
            assert!(s.is_ok_and(|s| (3..=5).contains(&s.room_count())));
        }
        let e = sample_room_spec(LayoutFamily::Procthor, 9, 9, &mut rng);
        assert_eq!(
            e,
            Err(HouseError::NoRoomSpec {
                layout: "procthor",
                rooms_min: 9,
                rooms_max: 9
            })
        );
        assert!(sample_room_spec(LayoutFamily::RobothorLike, 1, 1, &mut rng).is_err());
        // among the 4- and 5-room specs, the 4-room one has weight 5 of 7
        let mut n4 = 0;
        for _ in 0..7000 {
            if sample_room_spec(LayoutFamily::Procthor, 4, 5, &mut rng)
                .is_ok_and(|s| s.room_count() == 4)
            {
                n4 += 1;
            }
        }
        assert!((4700..5300).contains(&n4), "{n4}");
    }
}
