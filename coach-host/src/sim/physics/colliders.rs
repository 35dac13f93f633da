//! The static field (walls, goals, corner triangles) and the robots' wheel colliders, and who
//! touches whom.

use coach_core::field::{CORNER_LEG, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_SIZE, WALL_THICKNESS};
use rapier2d::prelude::{
    CoefficientCombineRule, ColliderBuilder, Group, InteractionGroups, InteractionTestMode, PhysicsWorld, Vector,
};

use super::{PhysicsConfig, finite_or};

/// Thickness of the wall colliders, m: more than the real walls', which changes nothing inside
/// the field and leaves nothing able to tunnel through them.
const WALL_COLLIDER_THICKNESS: f32 = 4.0 * WALL_THICKNESS;

/// Who touches whom: the ball, the robots' bodies and the walls all meet each other; the robots'
/// [`wheels`] meet the ball only, as FIRASim's touch nothing but the ball and the floor.
pub(super) const BALL_GROUPS: InteractionGroups = groups(Group::GROUP_1, Group::GROUP_2.union(Group::GROUP_3));
pub(super) const BODY_GROUPS: InteractionGroups = groups(Group::GROUP_2, Group::GROUP_1.union(Group::GROUP_2));
const WHEEL_GROUPS: InteractionGroups = groups(Group::GROUP_3, Group::GROUP_1);

const fn groups(memberships: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(memberships, filter, InteractionTestMode::And)
}

/// The robot's two wheels where they stand out of its sides (left and right of its heading), as
/// FIRASim builds them, in one collider of no mass of its own (the body's mass is the whole
/// robot's) that only the ball meets; `None` if the wheels do not stand out. Each wheel is the
/// polyline of its three faces out of the body, which the ball meets as it would a 5 mm box: a
/// body's colliders set how far it may move in a step before rapier sweeps it against the walls
/// (half its thinnest collider), and rapier leaves polylines out of that, so a robot is swept
/// above 1.1 m/s (its body) instead of above 0.075 m/s (a box wheel). That makes a match 13–15 %
/// faster; the fixture's 80 figures are unchanged but for one, by 0.001 m/s.
pub(super) fn wheels(config: &PhysicsConfig) -> Option<ColliderBuilder> {
    let thickness = finite_or(config.wheel_thickness, 0.0);
    let radius = finite_or(config.robot.wheel_radius, 0.0);
    if thickness <= 0.0 || radius <= 0.0 {
        return None;
    }
    let (inner, outer) = (ROBOT_SIZE / 2.0, ROBOT_SIZE / 2.0 + thickness);
    let vertices = [-1.0, 1.0]
        .into_iter()
        .flat_map(|side| {
            [(-radius, inner), (-radius, outer), (radius, outer), (radius, inner)]
                .map(|(x, y)| Vector::new(x, side * y))
        })
        .collect();
    let indices = [0, 4]
        .into_iter()
        .flat_map(|first| [[first, first + 1], [first + 1, first + 2], [first + 2, first + 3]])
        .collect();
    Some(
        ColliderBuilder::polyline(vertices, Some(indices))
            .mass(0.0)
            .friction(config.robot_friction.max(0.0))
            .restitution(0.0)
            .restitution_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(WHEEL_GROUPS),
    )
}

/// Adds the static colliders: side walls, end walls beside the goal mouths (which also form the
/// goals' side walls), goal back walls and corner triangles, all of the ball's restitution and
/// the robots' friction.
pub(super) fn build_walls(world: &mut PhysicsWorld, config: &PhysicsConfig) {
    let friction = config.robot_friction.max(0.0);
    let restitution = config.ball_wall_restitution.max(0.0);
    let t = WALL_COLLIDER_THICKNESS;
    let outer_x = HALF_LENGTH + GOAL_DEPTH + t;
    let mut walls = Vec::with_capacity(16);
    for sy in [-1.0, 1.0] {
        let centre = Vector::new(0.0, sy * (HALF_WIDTH + t / 2.0));
        walls.push(ColliderBuilder::cuboid(outer_x, t / 2.0).translation(centre));
    }
    let mouth = GOAL_WIDTH / 2.0;
    for sx in [-1.0, 1.0] {
        let end_half = Vector::new((GOAL_DEPTH + t) / 2.0, (HALF_WIDTH - mouth) / 2.0);
        for sy in [-1.0, 1.0] {
            let centre = Vector::new(sx * (HALF_LENGTH + end_half.x), sy * (mouth + end_half.y));
            walls.push(ColliderBuilder::cuboid(end_half.x, end_half.y).translation(centre));
            let corner = Vector::new(sx * HALF_LENGTH, sy * HALF_WIDTH);
            let along_x = corner - Vector::new(sx * CORNER_LEG, 0.0);
            let along_y = corner - Vector::new(0.0, sy * CORNER_LEG);
            let (b, c) = if sx * sy > 0.0 { (along_x, along_y) } else { (along_y, along_x) };
            walls.push(ColliderBuilder::triangle(corner, b, c));
        }
        let back = Vector::new(sx * (HALF_LENGTH + GOAL_DEPTH + t / 2.0), 0.0);
        walls.push(ColliderBuilder::cuboid(t / 2.0, mouth).translation(back));
    }
    for wall in walls {
        let wall = wall
            .friction(friction)
            .restitution(restitution)
            .restitution_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(BODY_GROUPS);
        world.insert_collider(wall, None);
    }
}
