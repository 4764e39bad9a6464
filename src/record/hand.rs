//! The hand's part of a [`Scene`], built from the hand model in one place.

use nalgebra::Point3;

use super::{FingertipSpec, LinkGeometry, LinkShape, Scene};
use crate::hand::{Finger, HandModel, Link};

impl From<&Link> for LinkGeometry {
    /// The link's name and its collision primitives at their poses in the link frame.
    fn from(link: &Link) -> Self {
        Self {
            name: link.name.clone(),
            shapes: link
                .collisions
                .iter()
                .map(|c| LinkShape::new(c.pose, c.shape))
                .collect(),
        }
    }
}

impl From<&Finger> for FingertipSpec {
    /// `finger{index}`, its distal link and the fingertip sphere's centre in that link.
    fn from(f: &Finger) -> Self {
        Self {
            name: format!("finger{}", f.index),
            tip_link: f.distal_link(),
            p_LT: Point3::from(f.p_D_tip),
        }
    }
}

impl Scene {
    /// Sets everything the scene shows of the hand: its links (palm first, in the model's
    /// order, which is the order of [`super::StepFrame::X_WL`]), its fingertips, the fingertip
    /// radius (the last finger's), the joint names and the tendon names `finger{i}_{tendon}`.
    pub fn set_hand(&mut self, hand: &HandModel) {
        self.links = hand.links.iter().map(LinkGeometry::from).collect();
        for f in &hand.fingers {
            self.fingers.push(FingertipSpec::from(f));
            self.fingertip_radius = f.tip_radius;
        }
        self.joints = hand.joints.iter().map(|j| j.name.clone()).collect();
        self.tendons = hand
            .fingers
            .iter()
            .flat_map(|f| {
                hand.tendons
                    .names
                    .iter()
                    .map(move |n| format!("finger{}_{n}", f.index))
            })
            .collect();
    }
}
