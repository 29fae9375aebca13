/* ah_vis: the per-frame numerics of aerohook.vision after ArUco's detection, in portable C99
 * (no allocation, no global state, no intrinsics: it runs on the Raspberry Pi 4 as on x86).
 *
 * - ah_vis_edge_fit: sub-pixel corners from the four outer edges of each marker (edge_refine.py
 *   documents the method);
 * - ah_vis_choose: which of a marker's two IPPE poses to report, whether it is ambiguous, whether
 *   an attitude prior resolved it, whether it passes the reprojection check (detect.py);
 * - ah_vis_rigid: one pose of a rigid marker set, Levenberg-Marquardt on all corners from each
 *   start, the ambiguity between the minima, the first-order covariance (vehicle_pose.py);
 * - ah_vis_body: the body pose and its MAVLink covariance from the ground set's pose.
 *
 * Camera model: OpenCV's pinhole with distortion (k1, k2, p1, p2, k3, k4, k5, k6, s1..s4), the
 * coefficients OpenCV's projectPoints / undistortPoints take, fx, fy, cx, cy from K (OpenCV's
 * projection ignores K's skew too). The tilted-sensor terms (tauX, tauY) are not modelled: the
 * caller refuses a camera with them.
 */
#ifndef AH_VIS_H
#define AH_VIS_H

#include <stddef.h>

#define AH_VIS_NDIST 12
#define AH_VIS_MAX_SAMPLES 64   /* edge fit: at most this many points per edge and per profile */
#define AH_VIS_MAX_POINTS 4096  /* rigid: at most this many corners in one set */
#define AH_VIS_MAX_STARTS 8

typedef struct {
    double fx, fy, cx, cy;
    double k[AH_VIS_NDIST];     /* k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 (missing ones 0) */
} ah_vis_cam_t;

/* ------------------------------------------------------------------ camera (ah_vis_camera.c) */
/* the distorted normalised point of (x, y); J (2 x 2, row-major) its derivative if not NULL */
void ah_vis_distort(const ah_vis_cam_t *c, double x, double y, double *xd, double *yd, double *J);
/* OpenCV's undistortPoints (no R, no P): 5 fixed-point iterations from the pixel (u, v), as
 * cv::undistortPoints' default criteria; the result is the normalised ideal point */
void ah_vis_undistort(const ah_vis_cam_t *c, double u, double v, double *x, double *y);
/* R (3 x 3 row-major) of a rotation vector; dR (3 x 9, dR[k*9 + j] = dR_j / dr_k) if not NULL */
void ah_vis_rodrigues(const double r[3], double R[9], double *dR);
/* the rotation vector of a rotation matrix (|r| <= pi) */
void ah_vis_rotvec(const double R[9], double r[3]);
/* angle of R_a^T R_b [rad] */
double ah_vis_rotation_angle(const double Ra[9], const double Rb[9]);
/* pixel of the object point X under the pose (r, t); J (2 x 6, row-major: d(u, v)/d(r, t)) if not
 * NULL; returns 0, or -1 for a point not in front of the camera (uv, J then unset) */
int ah_vis_project(const ah_vis_cam_t *c, const double R[9], const double *dR, const double t[3],
                   const double X[3], double uv[2], double *J);

/* ------------------------------------------------------------------ edge fit (ah_vis_edges.c) */
typedef struct {
    const unsigned char *img;   /* 8-bit grey, row stride `stride` bytes */
    long width, height, stride;
} ah_vis_image_t;

/* M markers' corners (M x 4 x 2, OpenCV order) -> refined corners `out` and `good` (1/0) per marker;
 * n points along each edge, m samples per profile (3 <= n, 7 <= m, both <= AH_VIS_MAX_SAMPLES),
 * `bits` data cells a side, max_move [px] the largest accepted corner move, max_depth [px] the
 * deepest profile half-length. A marker whose fit fails keeps its corners (good = 0). */
void ah_vis_edge_fit(const ah_vis_image_t *im, const ah_vis_cam_t *c, long M, const double *corners, int bits,
                     int n, int m, double max_move, double max_depth, double *out, unsigned char *good);

/* ------------------------------------------------------------------ IPPE (ah_vis_ippe.c) */
/* both poses (rvec, tvec, err) of a square marker of side `size` from its 4 corners [px] (OpenCV order),
 * the better first, err OpenCV's reprojectionError (RMS over the 8 coordinates [px]); returns 2, or 0
 * for a degenerate outline */
int ah_vis_ippe_square(const ah_vis_cam_t *c, const double corners[8], double size, double sol[2][7]);

/* ------------------------------------------------------------------ poses (ah_vis_pose.c) */
typedef struct {
    double ambiguity_ratio, ambiguity_margin_px;   /* ambiguous: alt <= ratio * best + margin */
    double harmless;                               /* [rad] two poses this close are either harmless */
    double max_reproj_px;
} ah_vis_choice_cfg_t;

/* One marker's IPPE solutions sol[k] = (rvec, tvec, err) with err OpenCV's reprojectionError (RMS
 * over the 2N coordinates), nsol of them; prior (3 x 3, marker -> camera) or NULL, tol [rad] how far
 * it may be off. Writes out[0] = best, out[1] = alt as (rvec, tvec, RMS corner distance [px]) (err
 * inf / alt absent as NaN) and flags = (number of solutions in front of the camera, ambiguous,
 * by_prior, passes the reprojection check). */
void ah_vis_choose(const ah_vis_choice_cfg_t *cfg, int nsol, const double sol[][7], const double *prior,
                   double tol, double out[2][7], int flags[4]);

typedef struct {
    double rvec[3], tvec[3];
    double reproj_px;          /* RMS corner distance at the pose */
    int ambiguous;
    double cov6[36];           /* sigma^2 (J^T J)^-1 of (rvec, tvec); inf where singular */
} ah_vis_rigid_t;

/* The pose of frame F from N corners (obj N x 3 in F, img N x 2 [px]); starts[s] = (rvec_CM, tvec_CM,
 * R_FM (9), t_FM (3)) a marker's pose and where that marker sits in F (T_CF = T_CM T_FM^-1). With
 * refine = 0 the first start is the pose (covariance only); else LM from each start, the lowest RMS
 * wins and another minimum with an attitude more than 5 degrees away that reprojects within ratio *
 * best + margin makes it ambiguous. The covariance's corner noise is never taken under sigma_floor [px].
 * Returns 0, -1 when no start ends in front of the camera. */
int ah_vis_rigid(const ah_vis_cam_t *c, long N, const double *obj, const double *img, int nstart,
                 const double starts[][18], int refine, double ratio, double margin, double sigma_floor,
                 ah_vis_rigid_t *res);

/* body pose from T_CW = (rvec, tvec) and its covariance, the extrinsic (R_BC, p_B): p_W, R_WB
 * (row-major), the 6 x 6 covariance of (x, y, z NED, roll, pitch, yaw of FRD in NED) and J, the
 * derivative of that pose by (rvec, tvec), the chain it is propagated through */
void ah_vis_body(const double rvec[3], const double tvec[3], const double cov6[36], const double R_BC[9],
                 const double p_B[3], double p_W[3], double R_WB[9], double cov_ned[36], double J[36]);

#endif
