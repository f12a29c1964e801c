/* Plain hand-written C reference of one full explicit-Euler step of the organoid
 * vertex model (energy + exact gradient + update), for calibrating `organoid bench`.
 * Same mathematics as organoid_cli/kernels/mechanics.py: every face (apical polygon,
 * basal polygon, lateral quad) is a fan of triangles around its vertex mean.
 * Faces are the flat list of organoid_cli.kernels.faces.build_faces: faces 0..Nc-1
 * apical, Nc..2Nc-1 basal, then the lateral quads; owners (cell, cell2) per face.
 * Build: gcc -O2 -shared -fPIC -o libreference_step.so reference_step.c -lm
 * (bench/compare_c.py does this and times it against the Numba kernel). */
#include <math.h>

static double face_pass1(const double *pos, const int *idx, int n, double *c, double *S,
                         double *dadc, double *u)
{
    double cx = 0, cy = 0, cz = 0;
    for (int i = 0; i < n; i++) { const double *p = pos + 3 * idx[i]; cx += p[0]; cy += p[1]; cz += p[2]; }
    cx /= n; cy /= n; cz /= n;
    double A = 0, sx = 0, sy = 0, sz = 0, dx = 0, dy = 0, dz = 0;
    const double *p0 = pos + 3 * idx[0];
    double ax = p0[0] - cx, ay = p0[1] - cy, az = p0[2] - cz;
    for (int i = 0; i < n; i++) {
        const double *q = pos + 3 * idx[(i + 1) % n];
        double bx = q[0] - cx, by = q[1] - cy, bz = q[2] - cz;
        double mx = ay * bz - az * by, my = az * bx - ax * bz, mz = ax * by - ay * bx;
        double m = sqrt(mx * mx + my * my + mz * mz);
        A += m; sx += mx; sy += my; sz += mz;
        double g = m > 0 ? 0.5 / m : 0.0;
        double ux = mx * g, uy = my * g, uz = mz * g;
        u[3 * i] = ux; u[3 * i + 1] = uy; u[3 * i + 2] = uz;
        double ex = bx - ax, ey = by - ay, ez = bz - az;
        dx += uy * ez - uz * ey; dy += uz * ex - ux * ez; dz += ux * ey - uy * ex;
        ax = bx; ay = by; az = bz;
    }
    c[0] = cx; c[1] = cy; c[2] = cz; S[0] = sx; S[1] = sy; S[2] = sz;
    dadc[0] = dx; dadc[1] = dy; dadc[2] = dz;
    return 0.5 * A;
}

double reference_steps(double *pos, int n_rows, const int *fptr, const int *fidx, int n_faces,
                       const int *own, int n_cells, double alpha, double beta,
                       double k_cell, const double *v0, double k_lumen, double v_lumen, double dt,
                       int n_steps, double *grad, double *cell_vol, double *fc, double *fs,
                       double *fd, double *fa, double *fu)
{
    double w = 0;
    for (int s = 0; s < n_steps; s++) {
        for (int c = 0; c < n_cells; c++) cell_vol[c] = 0;
        double lumen = 0;
        for (int f = 0; f < n_faces; f++) {
            int s0 = fptr[f], n = fptr[f + 1] - s0;
            fa[f] = face_pass1(pos, fidx + s0, n, fc + 3 * f, fs + 3 * f, fd + 3 * f, fu + 3 * s0);
            double vol = (fc[3*f] * fs[3*f] + fc[3*f+1] * fs[3*f+1] + fc[3*f+2] * fs[3*f+2]) / 6.0;
            if (f < n_cells) { cell_vol[own[2*f]] -= vol; lumen += vol; }
            else if (f < 2 * n_cells) cell_vol[own[2*f]] += vol;
            else { cell_vol[own[2*f]] += vol; cell_vol[own[2*f+1]] -= vol; }
        }
        for (int i = 0; i < 3 * n_rows; i++) grad[i] = 0;
        double dl = lumen - v_lumen, pl = 2 * k_lumen * dl, ea = 0, eb = 0, el = 0, ecv = 0;
        for (int f = 0; f < n_faces; f++) {
            double t, vc; int o = own[2*f];
            if (f < n_cells) { t = alpha; vc = pl - 2 * k_cell * (cell_vol[o] - v0[o]); ea += fa[f]; }
            else if (f < 2 * n_cells) { t = beta; vc = 2 * k_cell * (cell_vol[o] - v0[o]); eb += fa[f]; }
            else { int r = own[2*f+1]; t = 1; vc = 2 * k_cell * (cell_vol[o] - v0[o] - cell_vol[r] + v0[r]); el += fa[f]; }
            int s0 = fptr[f], n = fptr[f + 1] - s0; const int *idx = fidx + s0; const double *u = fu + 3 * s0;
            double cx = fc[3*f], cy = fc[3*f+1], cz = fc[3*f+2], v6 = vc / 6.0;
            double u0x = (t * fd[3*f] + v6 * fs[3*f]) / n, u0y = (t * fd[3*f+1] + v6 * fs[3*f+1]) / n,
                   u0z = (t * fd[3*f+2] + v6 * fs[3*f+2]) / n;
            int vp = idx[n - 1]; double qx = u[3*(n-1)], qy = u[3*(n-1)+1], qz = u[3*(n-1)+2];
            for (int i = 0; i < n; i++) {
                int vi = idx[i], vn = idx[(i + 1) % n];
                double px = pos[3*vp] - cx, py = pos[3*vp+1] - cy, pz = pos[3*vp+2] - cz;
                double nx = pos[3*vn] - cx, ny = pos[3*vn+1] - cy, nz = pos[3*vn+2] - cz;
                double ux = u[3*i], uy = u[3*i+1], uz = u[3*i+2];
                double dx = px - nx, dy = py - ny, dz = pz - nz;
                grad[3*vi]   += t * ((qy * pz - qz * py) - (uy * nz - uz * ny)) + v6 * (cy * dz - cz * dy) + u0x;
                grad[3*vi+1] += t * ((qz * px - qx * pz) - (uz * nx - ux * nz)) + v6 * (cz * dx - cx * dz) + u0y;
                grad[3*vi+2] += t * ((qx * py - qy * px) - (ux * ny - uy * nx)) + v6 * (cx * dy - cy * dx) + u0z;
                vp = vi; qx = ux; qy = uy; qz = uz;
            }
        }
        for (int c = 0; c < n_cells; c++) { double d = cell_vol[c] - v0[c]; ecv += d * d; }
        w = alpha * ea + beta * eb + el + k_cell * ecv + k_lumen * dl * dl;
        for (int i = 0; i < 3 * n_rows; i++) pos[i] -= dt * grad[i];
    }
    return w;
}
