/* ah_vis_edges: corners from the four outer edges of each marker (the method: edge_refine.py).
 *
 * Per edge: n profiles across it over its middle 70 % (t in [0.15, 0.85]), m samples each from
 * half a border cell outside to half a cell inside; the image is sampled bilinearly and rounded to
 * the 8-bit grey level as cv2.remap(INTER_LINEAR, BORDER_REPLICATE) does, so the crossings are
 * those the vectorised numpy fit finds. Each profile's crossing of the level half-way between
 * its outer and inner three samples is interpolated linearly; the crossings are undistorted, a
 * line is fitted to each edge (total least squares), and adjacent lines meet at the corners,
 * distorted back into the image. */
#include "ah_vis.h"

#include <math.h>

/* bilinear sample at (x, y), rounded to the 8-bit level as cv2.remap returns it; `inside`: the caller
 * knows 0 <= x < width - 1 and 0 <= y < height - 1 (no clamping, and truncation is floor) */
static inline double sample(const ah_vis_image_t *im, double x, double y, int inside)
{
    long x0, y0, x1, y1;
    double ax, ay, v;
    const unsigned char *r0, *r1;
    if (inside) {
        x0 = (long)x;
        y0 = (long)y;
        x1 = x0 + 1;
        y1 = y0 + 1;
        ax = x - (double)x0;
        ay = y - (double)y0;
    } else { /* BORDER_REPLICATE: every neighbour clamped into the image */
        double fx = floor(x), fy = floor(y);
        ax = x - fx;
        ay = y - fy;
        x0 = fx < 0.0 ? 0 : (fx >= (double)im->width ? im->width - 1 : (long)fx);
        y0 = fy < 0.0 ? 0 : (fy >= (double)im->height ? im->height - 1 : (long)fy);
        x1 = fx + 1.0 < 0.0 ? 0 : (fx + 1.0 >= (double)im->width ? im->width - 1 : (long)fx + 1);
        y1 = fy + 1.0 < 0.0 ? 0 : (fy + 1.0 >= (double)im->height ? im->height - 1 : (long)fy + 1);
    }
    r0 = im->img + y0 * im->stride;
    r1 = im->img + y1 * im->stride;
    v = (r0[x0] * (1.0 - ax) + r0[x1] * ax) * (1.0 - ay) + (r1[x0] * (1.0 - ax) + r1[x1] * ax) * ay;
    return (double)(long)(v + 0.5); /* v >= 0 */
}

static int within(const ah_vis_image_t *im, double x, double y)
{
    return x >= 0.0 && y >= 0.0 && x < (double)(im->width - 1) && y < (double)(im->height - 1);
}

/* The line n . x = rhs of one edge from its crossings in the ideal image; returns how many were used. */
static int fit_edge(const ah_vis_image_t *im, const ah_vis_cam_t *c, const double p0[2], const double ab[2],
                    const double step[2], int n, int m, double nrm[2], double *rhs)
{
    double ux[AH_VIS_MAX_SAMPLES], uy[AH_VIS_MAX_SAMPLES], prof[AH_VIS_MAX_SAMPLES];
    double sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0, cx, cy, ang;
    int s, j, cnt = 0;
    for (s = 0; s < n; s++) {
        double t = 0.15 + 0.7 * s / (n - 1), bx = p0[0] + t * ab[0], by = p0[1] + t * ab[1];
        double io_out, io_in, mid, u0 = -1.0, du = 2.0 / (m - 1), off;
        int jc = 0, in = within(im, bx - step[0], by - step[1]) && within(im, bx + step[0], by + step[1]);
        /* the three samples at each end set the level; then only as far as its first crossing (a
         * profile whose two ends are inside the image is inside all along) */
        for (j = 0; j < 3; j++) {
            double uo = u0 + j * du, ui = u0 + (m - 1 - j) * du;
            prof[j] = sample(im, bx + uo * step[0], by + uo * step[1], in);
            prof[m - 1 - j] = sample(im, bx + ui * step[0], by + ui * step[1], in);
        }
        io_out = (prof[0] + prof[1] + prof[2]) / 3.0;
        io_in = (prof[m - 3] + prof[m - 2] + prof[m - 1]) / 3.0;
        mid = 0.5 * (io_out + io_in);
        if (!(io_out - io_in > 20.0))
            continue; /* no dark-to-light step across this profile */
        for (j = 0; j < m; j++) {
            if (j >= 3 && j < m - 3) {
                double u = u0 + j * du;
                prof[j] = sample(im, bx + u * step[0], by + u * step[1], in);
            }
            if (prof[j] <= mid) {
                jc = j;
                break;
            }
        }
        if (jc == 0)
            continue; /* already dark outside, or no crossing */
        {
            double a = prof[jc - 1], b = prof[jc], d = a - b;
            off = u0 + (jc - 1 + (a - mid) / (d > 1e-9 ? d : 1e-9)) * du;
        }
        ah_vis_undistort(c, bx + off * step[0], by + off * step[1], &ux[cnt], &uy[cnt]);
        sx += ux[cnt];
        sy += uy[cnt];
        cnt++;
    }
    cx = cnt ? sx / cnt : 0.0;
    cy = cnt ? sy / cnt : 0.0;
    for (s = 0; s < cnt; s++) {
        double dx = ux[s] - cx, dy = uy[s] - cy;
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    /* the principal axis of the scatter: angle 0.5 atan2(2 s_xy, s_xx - s_yy); the normal is across it */
    ang = 0.5 * atan2(2.0 * sxy, sxx - syy);
    nrm[0] = -sin(ang);
    nrm[1] = cos(ang);
    *rhs = nrm[0] * cx + nrm[1] * cy;
    return cnt;
}

void ah_vis_edge_fit(const ah_vis_image_t *im, const ah_vis_cam_t *c, long M, const double *corners, int bits,
                     int n, int m, double max_move, double max_depth, double *out, unsigned char *good)
{
    long q;
    int need = n / 3 > 3 ? n / 3 : 3;
    for (q = 0; q < M; q++) {
        const double *cr = corners + 8 * q;
        double ab[4][2], len[4], area2 = 0.0, perim = 0.0, depth, nrm[4][2], rhs[4], uv[4][2];
        int e, ok = 1;
        for (e = 0; e < 4; e++) {
            int f = (e + 1) & 3;
            ab[e][0] = cr[2 * f] - cr[2 * e];
            ab[e][1] = cr[2 * f + 1] - cr[2 * e + 1];
            len[e] = sqrt(ab[e][0] * ab[e][0] + ab[e][1] * ab[e][1]);
            perim += len[e];
            area2 += cr[2 * e] * ab[e][1] - cr[2 * e + 1] * ab[e][0];
            ok &= len[e] >= 4.0;
        }
        /* profiles half a border cell each way, at least 1 px, at most max_depth */
        depth = perim * (0.125 / (bits + 2));
        depth = depth < 1.0 ? 1.0 : depth;
        depth = depth > max_depth ? max_depth : depth;
        for (e = 0; e < 4; e++) {
            /* the normal to the left of ab, (-ab_y, ab_x), points inwards when the outline's signed area is positive */
            double sc = (area2 < 0.0 ? -depth : depth) / (len[e] > 1e-9 ? len[e] : 1e-9), step[2];
            step[0] = -ab[e][1] * sc;
            step[1] = ab[e][0] * sc;
            ok &= fit_edge(im, c, cr + 2 * e, ab[e], step, n, m, nrm[e], &rhs[e]) >= need;
        }
        for (e = 0; e < 4 && ok; e++) {
            int p = (e + 3) & 3; /* corner e: edge e - 1 (into it) meets edge e (out of it) */
            double det = nrm[p][0] * nrm[e][1] - nrm[p][1] * nrm[e][0], X, Y, dx, dy;
            if (!(fabs(det) > 1e-12)) {
                ok = 0;
                break;
            }
            X = (rhs[p] * nrm[e][1] - nrm[p][1] * rhs[e]) / det;
            Y = (nrm[p][0] * rhs[e] - rhs[p] * nrm[e][0]) / det;
            ah_vis_distort(c, X, Y, &uv[e][0], &uv[e][1], NULL);
            uv[e][0] = c->fx * uv[e][0] + c->cx;
            uv[e][1] = c->fy * uv[e][1] + c->cy;
            dx = uv[e][0] - cr[2 * e];
            dy = uv[e][1] - cr[2 * e + 1];
            ok &= dx * dx + dy * dy <= max_move * max_move; /* a fit that moves a corner far is not trusted */
        }
        good[q] = (unsigned char)(ok != 0);
        for (e = 0; e < 8; e++)
            out[8 * q + e] = ok ? uv[e / 2][e % 2] : cr[e];
    }
}
