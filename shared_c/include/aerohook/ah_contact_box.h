/* ah_contact_box.h — compliant point contact with a cuboid resting on the ground (an
 * obstacle: the payload pallet while it is not carried).
 *
 * The box: bottom centre c_W, turned by yaw about z_W, extents size[3] along its own
 * x_P, y_P, z_P (frame {P}: origin at the bottom centre, z up). A point is inside when
 * |x_P| < size_x/2, |y_P| < size_y/2 and 0 < z_P < size_z (below the bottom is the
 * ground's business). Inside, it touches ONE face: the face it is anchored on while
 * the contact lasts, or at first touch the face of least penetration among the four
 * sides and the top (the bottom lies on the ground and is never chosen), so anything
 * coming from above lands on the top and a point pushed in from the side is pushed
 * back out horizontally. Keeping the face for the whole contact keeps the force from
 * flipping direction when a foot near an edge sinks a little.
 *
 * On that face the law is exactly the ground's (ah_contact.h, reused, not copied):
 * the point is expressed in the face's frame, tangents t1 = P axis (k+1) mod 3,
 * t2 = P axis (k+2) mod 3 for a face normal to P axis k, and "height" = the distance
 * above the face plane along its outward normal; ah_contact_force / _update /
 * _energy then run with that frame's plane at height 0, and the force is rotated back
 * into {W}. The friction anchor (ah_contact_state_t.anchor_W) therefore holds
 * FACE-frame coordinates here. The box does not move: it must be re-set (and the
 * states re-initialized) whenever the cuboid is put elsewhere.
 *
 * State per point lives in ah_contact_box_state_t (no hidden state). */
#ifndef AH_CONTACT_BOX_H
#define AH_CONTACT_BOX_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_contact.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_BOX_FACE_NONE 0
#define AH_BOX_FACE_XPOS 1 /* +x_P side */
#define AH_BOX_FACE_XNEG 2
#define AH_BOX_FACE_YPOS 3
#define AH_BOX_FACE_YNEG 4
#define AH_BOX_FACE_TOP 5

typedef struct {
    double center_W[3]; /* bottom centre [m] */
    double cos_yaw;     /* heading of x_P about z_W, kept as cos / sin */
    double sin_yaw;
    double half[3];     /* size_x/2, size_y/2, size_z (the top above the bottom) [m] */
} ah_contact_box_t;

typedef struct {
    ah_contact_state_t face_state; /* the ground law's state in the face's frame */
    int face;                      /* AH_BOX_FACE_* anchored on (NONE: out of contact) */
} ah_contact_box_state_t;

/* AH_OK, or AH_ERR_NONFINITE / AH_ERR_RANGE (a size <= 0); b untouched on failure. */
int ah_contact_box_set(ah_contact_box_t *b, const double center_W[3], double yaw, const double size[3]);

/* A point out of contact with the box. */
void ah_contact_box_state_init(ah_contact_box_state_t *cs);

/* Force of the box on a point at p_W moving at v_W ({W}); returns the normal force
 * f_n >= 0 (0: no contact) and fills f_W. Inputs must be finite. */
double ah_contact_box_force(const ah_contact_params_t *cp, const ah_contact_box_state_t *cs,
                            const ah_contact_box_t *b, const double p_W[3], const double v_W[3], double f_W[3]);

/* After a step: choose / keep the face, then ah_contact_update in its frame. */
void ah_contact_box_update(const ah_contact_params_t *cp, ah_contact_box_state_t *cs, const ah_contact_box_t *b,
                           const double p_W[3], const double v_W[3]);

/* Elastic energy in the point's contact springs against the box [J]. */
double ah_contact_box_energy(const ah_contact_params_t *cp, const ah_contact_box_state_t *cs,
                             const ah_contact_box_t *b, const double p_W[3]);

#ifdef __cplusplus
}
#endif
#endif /* AH_CONTACT_BOX_H */
