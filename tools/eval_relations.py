#!/usr/bin/python3
"""Independent implementation of fogslam's relation metric (Kuemmerle et al. 2009).

Shares no code with `fogslam eval`: it parses the CARMEN log (plain, .gz, .bz2; FLASER
and ROBOTLASER1 lines, odometry = the base pose on the line, its steps turned round where
the log's pose ignores reversing), the trajectory and the relations itself, with numpy.

  eval_relations.py --log L --traj T --relations R [--truth TRUTH] [--json]
                    [--relations-out CSV] [--odometry-lead-s S]
  eval_relations.py --log L --odom-traj OUT [--gate-trans-m 1.0] [--gate-rot-rad 0.5]

For each relation (ta, tb, d*): d = x_a^-1 (+) x_b; e = d*^-1 (+) d; translational error
|e.xy| (m), rotational |e.theta| (deg); mean and population std. Scans not in the
trajectory: x_s = x_p (+) (odom_p^-1 (+) odom_s), p = latest processed scan at or before s
in log order, or the first processed scan for scans before it. Timestamps match within
1e-4 s. ATE (with --truth): RMSE of the processed positions after the least-squares rigid
SE(2) alignment to the truth. --relations-out writes the per-relation CSV that
`fogslam eval --relations-out` writes (same header and columns; a_from/b_from "scan" for
a processed scan, "odometry" for one completed from odometry), via a temp file + rename.
--odometry-lead-s re-times the odometry like fogslam's [reader] odometry_lead_s (the
pose at ipc_timestamp - S, interpolated between the scans' own). The second form writes an odometry-only trajectory: the scans passing a 1 m / 0.5 rad
gate (first scan included), pose = odometry.
"""
import argparse
import bz2
import gzip
import json
import math
import os
import sys

import numpy as np

TOL = 1e-4


def wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def compose(a, b):
    """Row-wise a (+) b for arrays of shape (n, 3)."""
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    return np.stack([a[:, 0] + c * b[:, 0] - s * b[:, 1],
                     a[:, 1] + s * b[:, 0] + c * b[:, 1],
                     wrap(a[:, 2] + b[:, 2])], axis=1)


def inverse(a):
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    return np.stack([-c * a[:, 0] - s * a[:, 1], s * a[:, 0] - c * a[:, 1], wrap(-a[:, 2])], axis=1)


def between(a, b):
    return compose(inverse(a), b)


def open_text(path):
    if path.endswith('.gz'):
        return gzip.open(path, 'rt')
    if path.endswith('.bz2'):
        return bz2.open(path, 'rt')
    return open(path, 'r')


class SignedOdometry:
    """The log's odometry with each step's direction of travel from the latest tv: once a
    step advances more than 1 cm while tv < -0.05 m/s (a pose that ignores reversing),
    every step taken while tv < 0 has its translation negated (fogslam's CARMEN reader,
    "Reversing"). Steps chain over ODOM lines (scan lines when the log has none); a scan
    line's pose is its link's plus its offset from it."""

    def __init__(self):
        self.link_raw = None
        self.link_fixed = None
        self.unsigned = False
        self.tv = 0.0

    def pose(self, raw, link):
        raw = np.array([raw[0], raw[1], wrap(raw[2])])
        if self.link_raw is None:
            self.link_raw, self.link_fixed = raw, raw
            return raw
        step = between(self.link_raw[None], raw[None])[0]
        if not self.unsigned:
            if not (link and self.tv < -0.05 and step[0] > 0.01):
                if link:
                    self.link_raw, self.link_fixed = raw, raw
                return raw
            self.unsigned = True
        if self.tv < 0.0:
            step = np.array([-step[0], -step[1], step[2]])
        fixed = compose(self.link_fixed[None], step[None])[0]
        if link:
            self.link_raw, self.link_fixed = raw, fixed
        return fixed


def read_log(path, lead_s=0.0):
    """(timestamps, odometry (n,3)) of every laser scan, in log order."""
    ts, odom = [], []
    signed = SignedOdometry()
    odom_lines = 0
    with open_text(path) as f:
        for line_no, line in enumerate(f, 1):
            tok = line.split()
            if not tok:
                continue
            try:
                if tok[0] == 'ODOM':
                    signed.tv = float(tok[4])
                    signed.pose([float(tok[1]), float(tok[2]), float(tok[3])], True)
                    odom_lines += 1
                elif tok[0] == 'FLASER':
                    n = int(tok[1])
                    base = 2 + n  # x y theta odom_x odom_y odom_theta ipc host logger
                    raw = [float(tok[base + 3]), float(tok[base + 4]), float(tok[base + 5])]
                    odom.append(signed.pose(raw, odom_lines == 0))
                    ts.append(float(tok[base + 6]))
                elif tok[0] == 'ROBOTLASER1':
                    n = int(tok[8])
                    base = 9 + n
                    nr = int(tok[base])  # remission count
                    base += 1 + nr       # laser_x laser_y laser_theta robot_x robot_y robot_theta ...
                    # tv rv forward_safety side_safety [turn_axis] ipc_timestamp host logger
                    if len(tok) - base not in (13, 14):
                        raise ValueError('expected 13 or 14 fields after the remissions')
                    signed.tv = float(tok[base + 6])
                    raw = [float(tok[base + 3]), float(tok[base + 4]), float(tok[base + 5])]
                    odom.append(signed.pose(raw, odom_lines == 0))
                    ts.append(float(tok[-3]))
            except (ValueError, IndexError) as e:
                sys.exit('%s:%d: malformed %s line (%s)' % (path, line_no, tok[0], e))
    if not ts:
        sys.exit('%s: no laser scans' % path)
    ts, odom = np.array(ts), np.array(odom)
    if lead_s > 0:
        odom = retime(path, ts, odom, lead_s)
    return ts, odom


def retime(path, ts, odom, lead_s):
    """Odometry at ts - lead_s, interpolated between the scans' own (fogslam's
    ReaderOptions::odometry_lead_s); before the first scan: the first scan's."""
    if np.any(np.diff(ts) < 0):
        sys.exit('%s: --odometry-lead-s needs non-decreasing timestamps' % path)
    q = ts - lead_s
    out = np.repeat(odom[:1], len(ts), axis=0)
    j = np.searchsorted(ts, q, side='right') - 1  # last scan at or before q
    for i in np.nonzero(j >= 0)[0]:
        a = j[i]
        if a + 1 >= len(ts) or ts[a] == q[i]:
            out[i] = odom[a]
            continue
        f = (q[i] - ts[a]) / (ts[a + 1] - ts[a])
        out[i, :2] = odom[a, :2] + f * (odom[a + 1, :2] - odom[a, :2])
        out[i, 2] = wrap(odom[a, 2] + f * wrap(odom[a + 1, 2] - odom[a, 2]))
    return out


def read_table(path, cols, what):
    rows = []
    with open(path) as f:
        for line_no, line in enumerate(f, 1):
            s = line.strip()
            if not s or s.startswith('#'):
                continue
            tok = s.split()
            if len(tok) != cols:
                sys.exit('%s:%d: expected %d fields for %s, got %d' % (path, line_no, cols, what, len(tok)))
            rows.append([float(t) for t in tok])
    return np.array(rows).reshape(-1, cols)


def match(sorted_ts, order, t, what):
    """Index (into the unsorted array) of the scan nearest to each t, within TOL."""
    pos = np.searchsorted(sorted_ts, t)
    lo = np.clip(pos - 1, 0, len(sorted_ts) - 1)
    hi = np.clip(pos, 0, len(sorted_ts) - 1)
    dlo, dhi = np.abs(sorted_ts[lo] - t), np.abs(sorted_ts[hi] - t)
    pick = np.where(dhi < dlo, hi, lo)
    bad = np.minimum(dlo, dhi) > TOL
    if bad.any():
        sys.exit('%d %s timestamp(s) match no scan of the log, first %.6f' % (bad.sum(), what, t[bad][0]))
    return order[pick]


CSV_HEADER = 't_a,t_b,dx,dy,dtheta,est_dx,est_dy,est_dtheta,trans_err_m,rot_err_deg,a_from,b_from'


def write_relations_csv(path, rel, dstar, d, trans, rot, from_a, from_b):
    lines = [CSV_HEADER]
    for i in range(len(rel)):
        lines.append('%.6f,%.6f,%s,%s,%s' % (
            rel[i, 0], rel[i, 1],
            ','.join('%.9f' % v for v in (*dstar[i], *d[i], trans[i], rot[i])),
            'scan' if from_a[i] else 'odometry', 'scan' if from_b[i] else 'odometry'))
    tmp = path + '.tmp'
    with open(tmp, 'w') as f:
        f.write('\n'.join(lines) + '\n')
    os.replace(tmp, path)


def evaluate(log, traj_path, rel_path, truth_path=None, relations_out=None, lead_s=0.0):
    ts, odom = read_log(log, lead_s)
    order = np.argsort(ts, kind='stable')
    sts = ts[order]
    traj = read_table(traj_path, 4, 'ipc_timestamp x y theta')
    rel = read_table(rel_path, 8, 't1 t2 x y z roll pitch yaw')
    if len(traj) == 0 or len(rel) == 0:
        sys.exit('empty trajectory or relations')
    proc_idx = match(sts, order, traj[:, 0], 'trajectory')
    n = len(ts)
    est = np.full((n, 3), np.nan)
    est[proc_idx] = traj[:, 1:4]
    processed = np.zeros(n, bool)
    processed[proc_idx] = True
    # p(s): latest processed index at or before s, else the first processed one.
    idx = np.where(processed, np.arange(n), -1)
    p = np.maximum.accumulate(idx)
    p[p < 0] = np.flatnonzero(processed)[0]
    poses = compose(est[p], between(odom[p], odom))
    poses[processed] = est[processed]
    a = match(sts, order, rel[:, 0], 'relation')
    b = match(sts, order, rel[:, 1], 'relation')
    d = between(poses[a], poses[b])
    dstar = np.stack([rel[:, 2], rel[:, 3], wrap(rel[:, 7])], axis=1)
    e = between(dstar, d)
    trans = np.hypot(e[:, 0], e[:, 1])
    rot = np.degrees(np.abs(wrap(e[:, 2])))
    out = {'relations': int(len(rel)),
           'trans_mean_m': float(trans.mean()), 'trans_std_m': float(trans.std()),
           'rot_mean_deg': float(rot.mean()), 'rot_std_deg': float(rot.std())}
    if truth_path:
        truth = read_table(truth_path, 4, 'ipc_timestamp x y theta')
        tord = np.argsort(truth[:, 0], kind='stable')
        ti = match(truth[tord, 0], tord, traj[:, 0], 'trajectory-vs-truth')
        P, Q = traj[:, 1:3], truth[ti, 1:3]
        Pc, Qc = P - P.mean(0), Q - Q.mean(0)
        # Kabsch in 2-D via SVD of the cross-covariance (reflections excluded).
        U, _, Vt = np.linalg.svd(Pc.T @ Qc)
        D = np.diag([1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
        R = Vt.T @ D @ U.T
        res = (R @ Pc.T).T - Qc
        out['ate_rmse_m'] = float(math.sqrt((res ** 2).sum(1).mean()))
    if relations_out:  # last, so a failure above leaves no file
        write_relations_csv(relations_out, rel, dstar, d, trans, rot, processed[a], processed[b])
    return out


def write_odom_traj(log, out, gate_t, gate_r):
    ts, odom = read_log(log)
    rows = [0]
    for i in range(1, len(ts)):
        d = between(odom[rows[-1]][None], odom[i][None])[0]
        if math.hypot(d[0], d[1]) >= gate_t or abs(d[2]) >= gate_r:
            rows.append(i)
    with open(out, 'w') as f:
        for i in rows:
            f.write('%.6f %.6f %.6f %.6f\n' % (ts[i], odom[i, 0], odom[i, 1], odom[i, 2]))
    return len(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--log', required=True)
    ap.add_argument('--traj')
    ap.add_argument('--relations')
    ap.add_argument('--truth')
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--relations-out', help='write the per-relation CSV here')
    ap.add_argument('--odom-traj', help='write the gated odometry trajectory here and exit')
    ap.add_argument('--gate-trans-m', type=float, default=1.0)
    ap.add_argument('--gate-rot-rad', type=float, default=0.5)
    ap.add_argument('--odometry-lead-s', type=float, default=0.0,
                    help="re-time the odometry as fogslam's [reader] odometry_lead_s does")
    a = ap.parse_args()
    if a.odom_traj:
        print('%d rows -> %s' % (write_odom_traj(a.log, a.odom_traj, a.gate_trans_m, a.gate_rot_rad), a.odom_traj))
        return
    if not a.traj or not a.relations:
        ap.error('--traj and --relations are required')
    if not 0 <= a.odometry_lead_s <= 10:
        ap.error('--odometry-lead-s must be in [0, 10]')
    r = evaluate(a.log, a.traj, a.relations, a.truth, a.relations_out, a.odometry_lead_s)
    if a.json:
        print(json.dumps(r, separators=(',', ':')))
    else:
        print('relations %d\ntranslational error: %.4f +- %.4f m\nrotational error: %.4f +- %.4f deg'
              % (r['relations'], r['trans_mean_m'], r['trans_std_m'], r['rot_mean_deg'], r['rot_std_deg']))
        if 'ate_rmse_m' in r:
            print('ATE (RMSE, SE(2)-aligned): %.4f m' % r['ate_rmse_m'])


if __name__ == '__main__':
    main()
