#pragma once
//! \file collision.hpp The cell and the arm's body: obstacles, link and tool shapes, the sphere clearance
//! term of the search (signed distance of spheres fitted to the arm, cuRobo's smooth hinge, its analytic
//! gradient) and the exact check of a path with FCL on the exact geometry.
//!
//! Frames: the arm's shapes hang on the frames of the robot's KDL chain (Robot::chain(), the tool segment
//! last when a tool is set): frame 0 is the base, frame i the frame after chain segment i - 1 (i = 1..n).
//! Obstacles are in the robot's base frame. Metres and radians throughout.

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pathopt/robot.hpp"
#include "pathopt/types.hpp"

namespace pathopt {

//! Triangle indices, one triangle per row.
using RowMatrixX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

//! An immutable closed triangle mesh.
struct Mesh {
    RowMatrixX3d vertices;   //!< [m]
    RowMatrixX3i triangles;  //!< vertex indices [-]
    std::string source;      //!< the file it was read from, or a description [-]
    std::uint64_t hash = 0;  //!< content hash of vertices and triangles (FNV-1a 64) [-]
};

//! A mesh from vertices and triangles; throws Error unless it is non-empty, every index valid and every
//! edge shared by exactly two triangles (closed, so that inside and outside are defined).
std::shared_ptr<const Mesh> make_mesh(RowMatrixX3d vertices, RowMatrixX3i triangles, std::string source);
//! A mesh file (STL binary or ASCII, OBJ, and what else assimp reads), every coordinate times `scale`
//! [m per file unit]; identical vertices joined. Throws Error for an unreadable, empty or open mesh.
std::shared_ptr<const Mesh> load_mesh(const std::string& path, double scale = 1.0);

//! What a shape is.
enum class ShapeKind { Sphere, Capsule, Box, Cylinder, Plane, Mesh };
std::string to_string(ShapeKind kind);

//! One solid: a primitive or a mesh, placed by `pose` in the frame it is attached to.
struct Shape {
    ShapeKind kind = ShapeKind::Sphere;
    double radius = 0.0;             //!< sphere, capsule, cylinder [m]
    double length = 0.0;             //!< capsule (between its end spheres' centres), cylinder; along pose z [m]
    Eigen::Vector3d size = Eigen::Vector3d::Zero();  //!< box edge lengths along pose x, y, z [m]
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  //!< shape frame in its parent frame [m]
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  //!< plane: unit normal (parent frame) [-]
    double offset = 0.0;             //!< plane: solid where normal . p < offset [m]
    std::shared_ptr<const Mesh> mesh;  //!< mesh: in the shape frame [m]

    static Shape sphere(double radius, const Eigen::Vector3d& centre);
    //! A capsule whose axis runs from a to b (parent frame) [m].
    static Shape capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius);
    static Shape box(const Eigen::Vector3d& size, const Eigen::Isometry3d& pose);
    static Shape cylinder(double radius, double length, const Eigen::Isometry3d& pose);
    static Shape plane(const Eigen::Vector3d& normal, double offset);
    static Shape from_mesh(std::shared_ptr<const Mesh> mesh, const Eigen::Isometry3d& pose);
    //! Throws Error naming `what` for a non-positive or non-finite size, a zero plane normal, a missing mesh.
    void check(const std::string& what) const;
};

//! A pose from x, y, z [m] and fixed-axis rotations about x, then y, then z [rad] (URDF's rpy).
Eigen::Isometry3d pose_xyz_rpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

//! A named solid of the cell, in the robot's base frame.
struct Obstacle {
    std::string name;
    Shape shape;
};

//! The cell: obstacles in the robot's base frame and the clearance every arm point must keep.
struct Scene {
    std::vector<Obstacle> obstacles;
    double clearance = 0.01;  //!< required distance of every arm and tool point to every obstacle [m]
};

//! A shape carried by the arm on frame `frame` (see the file's note), named after its link.
struct BodyPart {
    std::string link;  //!< the link it belongs to (a URDF link, link1.., "tool") [-]
    int frame = 0;     //!< frame index on Robot::chain(), 0 = base [-]
    Shape shape;       //!< in that frame [m]
};

//! The arm's (and the tool's) collision geometry.
struct ArmBody {
    std::vector<BodyPart> parts;
    //! Link pairs never checked against each other (besides neighbours: links one joint apart, and parts of
    //! one link) [-].
    std::vector<std::pair<std::string, std::string>> allowed_pairs;
};

//! The frame index of a URDF link on robot.chain() (0 for the chain's base link, "tool" for the tool frame
//! when the robot has one); throws Error naming the chain's links.
int link_frame(const Robot& robot, const std::string& link, const std::string& base_link);

//! How the spheres of the search are fitted.
struct SphereFitOptions {
    //! Sphere spacing along a capsule or cylinder axis, as a fraction of its radius [-]
    double spacing = 0.75;
    //! Largest number of spheres per box, cylinder or mesh part (a grid over its extent) [-]
    int max_per_part = 64;
};

//! One sphere of the search's arm model.
struct BodySphere {
    int part = 0;                                     //!< the BodyPart it covers [-]
    int frame = 0;                                    //!< frame it hangs on [-]
    Eigen::Vector3d centre = Eigen::Vector3d::Zero(); //!< in that frame [m]
    double radius = 0.0;                              //!< [m]
};

//! How well the spheres cover one part.
struct FitReport {
    std::string link;
    std::string shape;      //!< the part's kind [-]
    int spheres = 0;        //!< [-]
    double coverage = 0.0;  //!< share of points sampled in the part inside some sphere [-]
    double protrusion = 0.0;  //!< largest distance of a sphere point outside the part's bounding shape [m]
};

//! Where a path comes closest to the cell.
struct Closest {
    double distance = std::numeric_limits<double>::infinity();  //!< signed: < 0 penetration depth [m]
    int segment = -1;       //!< segment of the path [-]
    double u = 0.0;         //!< path parameter (segment + fraction) [-]
    std::string link;       //!< the arm's link [-]
    std::string obstacle;   //!< the obstacle, or "self:LINK" for the arm's own link [-]
    Eigen::Vector3d point_arm = Eigen::Vector3d::Zero();       //!< nearest point on the arm [m]
    Eigen::Vector3d point_obstacle = Eigen::Vector3d::Zero();  //!< nearest point on the obstacle [m]
};

//! The exact check of a whole path.
struct PathCheck {
    Closest closest;                 //!< over the whole path
    std::vector<Closest> segments;   //!< per segment
    //! A guaranteed lower bound of the clearance between the checked configurations [m].
    double lower_bound = std::numeric_limits<double>::infinity();
    long configurations = 0;         //!< configurations checked [-]
    double max_step = 0.0;           //!< largest bound on any arm point's motion between checks [m]
};

//! Options of the exact check.
struct CheckOptions {
    //! Every arm point moves at most this far between checked configurations (within `fine_band` of the
    //! required clearance, by default everywhere) [m].
    double step = 1e-3;
    //! Farther than this beyond the clearance, the step may grow to a quarter of the spare distance (never
    //! missing a point below the clearance: the bound is reported as PathCheck::lower_bound); infinite by
    //! default: the step is `step` everywhere [m].
    double fine_band = std::numeric_limits<double>::infinity();
};

//! The cell, the arm's body and the spheres fitted to it, for one robot: immutable, thread-safe. Parts on
//! frames no joint moves (the fixed base) are checked against the arm itself, never against the cell: they
//! stand where the robot is mounted, which no path changes.
class CollisionModel {
public:
    CollisionModel(const Robot& robot, ArmBody body, Scene scene, SphereFitOptions fit = {});
    ~CollisionModel();
    CollisionModel(const CollisionModel&) = delete;
    CollisionModel& operator=(const CollisionModel&) = delete;

    const Robot& robot() const { return robot_; }
    const ArmBody& body() const { return body_; }
    const Scene& scene() const { return scene_; }
    const std::vector<BodySphere>& spheres() const { return spheres_; }
    const std::vector<FitReport>& fit_report() const { return fit_report_; }
    //! Part index pairs checked for self-collision [-].
    const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }
    int frames() const { return static_cast<int>(segments_.size()) + 1; }
    //! Per chain segment its joint's index, -1 for a fixed segment [-].
    const std::vector<int>& joint_of_segment() const { return joint_of_segment_; }

    //! Every frame at q [m]: frames() poses.
    void frame_poses(const double* q, std::vector<Eigen::Isometry3d>& out) const;
    //! The exact (FCL) smallest signed distance of the arm to the cell and to itself at q [m], where.
    Closest distance(const Eigen::Ref<const Eigen::VectorXd>& q) const;
    //! The exact check of a sampled path: rows of Q in path order [rad], segment and u of each row; the
    //! motion between rows is taken linear in the joints and subdivided so that every arm point moves at
    //! most options.step between checks (more where far from the cell, see CheckOptions).
    PathCheck check_path(const Eigen::Ref<const RowMatrixXd>& Q, const std::vector<int>& segment,
                         const std::vector<double>& u, CheckOptions options = {}) const;
    //! The smallest sphere-model signed distance at q (the search's view) [m].
    double sphere_distance(const Eigen::Ref<const Eigen::VectorXd>& q) const;
    //! Signed distance of a point to obstacle k and its gradient (the search's closed forms / mesh grid) [m].
    double obstacle_sdf(int k, const Eigen::Vector3d& p, Eigen::Vector3d* grad) const;
    //! Bound on how far any arm point moves per radian of joint j [m/rad].
    const Eigen::VectorXd& reach() const { return reach_; }

    struct Impl;
    const Impl& impl() const { return *impl_; }

private:
    Robot robot_;
    ArmBody body_;
    Scene scene_;
    std::vector<KDL::Segment> segments_;
    std::vector<int> joint_of_segment_;  // joint index, -1 fixed
    std::vector<BodySphere> spheres_;
    std::vector<FitReport> fit_report_;
    std::vector<std::pair<int, int>> self_pairs_;
    Eigen::VectorXd reach_;
    std::unique_ptr<Impl> impl_;
};

//! The TCP corridor: every TCP point of segment s within `radius` of the polyline paths[s].
struct Corridor {
    double radius = 0.05;                //!< [m]
    std::vector<RowMatrixX3d> paths;     //!< per segment, the program's own TCP path [m]
};

//! Options of the clearance term (fields of ProblemOptions).
struct ClearanceTermOptions {
    double weight = 1e3;   //!< weight of the hinge integral [m/m]
    double eta = 0.01;     //!< activation distance of the smooth hinge [m]
    double margin = 0.005; //!< the search keeps this much beyond the scene's clearance [m]
    int density = 8;       //!< samples per station interval [-]
};

namespace detail {
//! The clearance term (and corridor term) of one spline piece. S, V: its M stations and velocities; the
//! samples are at t = i / density of every station interval (and the last station). Each sample keeps the
//! clearance + margin + half the bound on how far the spheres move to its neighbour samples (so that the
//! sphere model keeps the clearance between samples too; against the arm itself the bound of the joints
//! between the two frames, and the requirement less the two parts' sphere protrusions). A frame-obstacle or
//! frame-frame pair is evaluated only once the motion bound since its last bounding-sphere distance could
//! reach the requirement (conservative advancement: the same value and gradient as evaluating every pair). first_segment: the
//! path segment of the piece's first station interval; intervals_per_segment: nodes + 1. Adds the gradient
//! with respect to S and V to gS and gV when want_grad (scaled by the weights). Returns the weighted term.
double clearance_term(const CollisionModel* model, const Corridor* corridor, const ClearanceTermOptions& o,
                      double w_corridor, const RowMatrixXd& S, const RowMatrixXd& V, int first_segment,
                      int intervals_per_segment, bool want_grad, RowMatrixXd& gS, RowMatrixXd& gV,
                      const Robot& robot, double* min_distance);
}  // namespace detail

}  // namespace pathopt
