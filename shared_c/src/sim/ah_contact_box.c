/* ah_contact_box.c — point contact with a resting cuboid: pick the face, express the
 * point in that face's frame and apply the ground law of ah_contact.c there; see
 * ah_contact_box.h. */
#include "aerohook/ah_contact_box.h"

#include <math.h>

/* face -> P axis of its outward normal and the normal's sign (index 0: NONE, unused) */
static const int face_axis[6] = {0, 0, 0, 1, 1, 2};
static const double face_sign[6] = {0.0, 1.0, -1.0, 1.0, -1.0, 1.0};
/* candidate order at first touch: the top first, so a tie lands on the top */
static const int face_order[5] = {AH_BOX_FACE_TOP, AH_BOX_FACE_XPOS, AH_BOX_FACE_XNEG, AH_BOX_FACE_YPOS,
                                  AH_BOX_FACE_YNEG};

int ah_contact_box_set(ah_contact_box_t *b, const double center_W[3], double yaw, const double size[3])
{
    int i;
    if (!b || !center_W || !size) return AH_ERR_ARG;
    for (i = 0; i < 3; ++i)
        if (!isfinite(center_W[i]) || !isfinite(size[i])) return AH_ERR_NONFINITE;
    if (!isfinite(yaw)) return AH_ERR_NONFINITE;
    for (i = 0; i < 3; ++i)
        if (!(size[i] > 0.0)) return AH_ERR_RANGE;
    for (i = 0; i < 3; ++i) b->center_W[i] = center_W[i];
    b->cos_yaw = cos(yaw);
    b->sin_yaw = sin(yaw);
    b->half[0] = 0.5 * size[0];
    b->half[1] = 0.5 * size[1];
    b->half[2] = size[2];
    return AH_OK;
}

void ah_contact_box_state_init(ah_contact_box_state_t *cs)
{
    ah_contact_state_init(&cs->face_state);
    cs->face = AH_BOX_FACE_NONE;
}

/* p_W, v_W in {P} (the box is at rest: velocities only turn) */
static void to_box(const ah_contact_box_t *b, const double p_W[3], const double v_W[3], double pP[3], double vP[3])
{
    double dx = p_W[0] - b->center_W[0], dy = p_W[1] - b->center_W[1];
    pP[0] = b->cos_yaw * dx + b->sin_yaw * dy;
    pP[1] = -b->sin_yaw * dx + b->cos_yaw * dy;
    pP[2] = p_W[2] - b->center_W[2];
    if (vP) {
        vP[0] = b->cos_yaw * v_W[0] + b->sin_yaw * v_W[1];
        vP[1] = -b->sin_yaw * v_W[0] + b->cos_yaw * v_W[1];
        vP[2] = v_W[2];
    }
}

/* height of the point above a face's plane along its outward normal (< 0: behind it) */
static double face_height(const ah_contact_box_t *b, int face, const double pP[3])
{
    int k = face_axis[face];
    return face_sign[face] * pP[k] - b->half[k];
}

/* The face the point touches, NONE when outside the box. */
static int touched_face(const ah_contact_box_state_t *cs, const ah_contact_box_t *b, const double pP[3])
{
    double best = 0.0;
    int i, face = AH_BOX_FACE_NONE;
    if (!(fabs(pP[0]) < b->half[0] && fabs(pP[1]) < b->half[1] && pP[2] > 0.0 && pP[2] < b->half[2]))
        return AH_BOX_FACE_NONE;
    if (cs->face != AH_BOX_FACE_NONE && cs->face_state.active) return cs->face;
    for (i = 0; i < 5; ++i) {
        double depth = -face_height(b, face_order[i], pP);
        if (face == AH_BOX_FACE_NONE || depth < best) {
            best = depth;
            face = face_order[i];
        }
    }
    return face;
}

/* {P} -> the face's frame: [along t1, along t2, height above the face] */
static void to_face(const ah_contact_box_t *b, int face, const double pP[3], const double vP[3], double pF[3],
                    double vF[3])
{
    int k = face_axis[face], t1 = (k + 1) % 3, t2 = (k + 2) % 3;
    pF[0] = pP[t1];
    pF[1] = pP[t2];
    pF[2] = face_height(b, face, pP);
    if (vF) {
        vF[0] = vP[t1];
        vF[1] = vP[t2];
        vF[2] = face_sign[face] * vP[k];
    }
}

double ah_contact_box_force(const ah_contact_params_t *cp, const ah_contact_box_state_t *cs,
                            const ah_contact_box_t *b, const double p_W[3], const double v_W[3], double f_W[3])
{
    double pP[3], vP[3], pF[3], vF[3], fF[3], fP[3], fn;
    int face, k, t1, t2;
    f_W[0] = f_W[1] = f_W[2] = 0.0;
    pF[2] = p_W[2] - b->center_W[2];
    if (!(pF[2] > 0.0 && pF[2] < b->half[2])) return 0.0; /* above or below the box: touched_face's height test */
    to_box(b, p_W, v_W, pP, vP);
    face = touched_face(cs, b, pP);
    if (face == AH_BOX_FACE_NONE) return 0.0;
    to_face(b, face, pP, vP, pF, vF);
    /* the state's anchor belongs to this face only if it was formed on it */
    if (cs->face == face) {
        fn = ah_contact_force(cp, &cs->face_state, 0.0, pF, vF, fF);
    } else {
        ah_contact_state_t fresh;
        ah_contact_state_init(&fresh);
        fn = ah_contact_force(cp, &fresh, 0.0, pF, vF, fF);
    }
    if (!(fn > 0.0)) return 0.0;
    k = face_axis[face];
    t1 = (k + 1) % 3;
    t2 = (k + 2) % 3;
    fP[t1] = fF[0];
    fP[t2] = fF[1];
    fP[k] = face_sign[face] * fF[2];
    f_W[0] = b->cos_yaw * fP[0] - b->sin_yaw * fP[1];
    f_W[1] = b->sin_yaw * fP[0] + b->cos_yaw * fP[1];
    f_W[2] = fP[2];
    return fn;
}

void ah_contact_box_update(const ah_contact_params_t *cp, ah_contact_box_state_t *cs, const ah_contact_box_t *b,
                           const double p_W[3], const double v_W[3])
{
    double pP[3], vP[3], pF[3], vF[3];
    int face;
    to_box(b, p_W, v_W, pP, vP);
    face = touched_face(cs, b, pP);
    if (face == AH_BOX_FACE_NONE) {
        ah_contact_box_state_init(cs);
        return;
    }
    if (face != cs->face) ah_contact_state_init(&cs->face_state); /* a new face: anchor afresh */
    to_face(b, face, pP, vP, pF, vF);
    ah_contact_update(cp, &cs->face_state, 0.0, pF, vF);
    cs->face = cs->face_state.active ? face : AH_BOX_FACE_NONE;
}

double ah_contact_box_energy(const ah_contact_params_t *cp, const ah_contact_box_state_t *cs,
                             const ah_contact_box_t *b, const double p_W[3])
{
    double pP[3], pF[3];
    ah_contact_state_t fresh;
    int face;
    to_box(b, p_W, NULL, pP, NULL);
    face = touched_face(cs, b, pP);
    if (face == AH_BOX_FACE_NONE) return 0.0;
    to_face(b, face, pP, NULL, pF, NULL);
    if (cs->face == face) return ah_contact_energy(cp, &cs->face_state, 0.0, pF);
    ah_contact_state_init(&fresh);
    return ah_contact_energy(cp, &fresh, 0.0, pF);
}
