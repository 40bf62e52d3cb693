# Checks of the segmented walls of yade_segments.py (bench/peers/README.md, "Walls whose
# surfaces follow the sample"):
#  1. contact force: one sphere (R = 5 mm) at an overlap of 10 um against a YADE Wall, a segment,
#     and a junction between two segments, with and without the segments' alternating mask bits,
#     against biax's flat-wall Hertz force 4/3 G/(1-nu) sqrt(R) d^1.5;
#     and a sphere sliding along a wall at rest across junctions (the hand-over of its contact);
#  2. affine motion: disks along the four walls of a 0.35 m box, each overlapping its wall, moved
#     with the affine field v = (l_xx (x - x0), l_yy (y - y0)) (l_xx = -l_yy = 0.5 /s, to a strain
#     of 1e-4) with the walls moving normally with the same field, against YADE Walls, segmented
#     walls at rest along themselves and segmented walls that follow the field. Friction must
#     reach mu N on the walls at rest (the slip, up to 35 um, is 10x the elastic limit) and stay
#     near zero on the following walls (the slip left is l_xx (x - x_segment centre) t <= 0.13 um).
#
#   yade -n -x bench/peers/check_segments.py [segment_mm=2.5]
import math
import os
import random
import sys

from yade import utils

# (yade runs this with its own __file__; the script is argv[0])
sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import yade_segments as seg  # noqa: E402

check_opts = dict(a.split('=', 1) for a in sys.argv[1:] if '=' in a)
segment_length = float(check_opts.get('segment_mm', 2.5)) * 1e-3
# biax's defaults (material.shear_modulus, poisson_ratio, density, friction = wall_friction)
G, nu, rho, mu = 26e9, 0.3, 2710.0, 0.2
E = 2 * G * (1 + nu)
E_wall = (1 + nu) * G / (1 / math.sqrt(2) - 0.5)  # as yade_biaxial.py: biax's flat-wall force


def biax_wall_force(r, d):
    return 4.0 / 3.0 * G / (1 - nu) * math.sqrt(r) * d ** 1.5


def scene(verlet):
    O.reset()
    wall_mat = O.materials.append(FrictMat(young=E_wall, poisson=nu, density=rho, frictionAngle=math.atan(mu)))
    sphere_mat = O.materials.append(FrictMat(young=E, poisson=nu, density=rho, frictionAngle=math.atan(mu)))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Box_Aabb()], verletDist=verlet, label='collider'),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_MindlinPhys()], [Law2_ScGeom_MindlinPhys_Mindlin()]),
        NewtonIntegrator(damping=0, gravity=(0, 0, 0)),
    ]
    O.dt = 1e-7
    return wall_mat, sphere_mat


# 1. one contact at d = 10 um
r, d = 0.005, 10e-6
print('1. sphere R = 5 mm at overlap 10 um: biax flat wall %.4f N' % biax_wall_force(r, d))


def one_sphere(x, build):
    wall_mat, sphere_mat = scene(0.0)
    s = O.bodies.append(utils.sphere((x, r - d, 0), r, material=sphere_mat))
    O.bodies[s].state.blockedDOFs = 'xyzXYZ'
    walls = build(wall_mat, s)
    O.step()
    contacts = [i for i in O.interactions.withBody(s) if i.isReal]
    return O.forces.f(s)[1], len(contacts), walls


print('   YADE Wall:                       %.4f N, %d contact' % one_sphere(0.05, lambda m, s: O.bodies.append(
    utils.wall(0, axis=1, sense=1, material=m)))[:2])
L = segment_length
n_box = 0.1 / L  # segments of a 0.1 m wall
mid = (round(0.5 * n_box) - 0.5) * L  # the middle of a segment
junction = round(0.5 * n_box) * L
for label, x in (('segment, centre over its middle', mid), ('segment junction, centre on it', junction),
                 ('segment junction, centre 0.2 mm off', junction + 0.2e-3)):
    f, n, _ = one_sphere(x, lambda m, s: seg.SegmentedWalls((0, 0, 0.1, 0.1), m, [(s, r)], L, collider, listed=()))
    print('   %-33s %.4f N, %d contact' % (label + ':', f, n))


def plain_boxes(m, s):
    # the same row without the alternating bits: every box meets the sphere
    for k in range(int(round(n_box))):
        O.bodies.append(utils.box(((k + 0.5) * L, -0.5 * 0.5 * 0.003, 0), (0.5 * L, 0.5 * 0.5 * 0.003, r),
                                  fixed=True, material=m, mask=3))


for label, x in (('junction without the mask bits:', junction), ('0.2 mm off, without the bits:', junction + 0.2e-3)):
    print('   %-33s %.4f N, %d contacts' % ((label,) + one_sphere(x, plain_boxes)[:2]))


# a sphere sliding along a wall at rest at constant overlap, across junctions (hand-overs)
def slide(segmented, speed=1.0, distance=0.01):
    wall_mat, sphere_mat = scene(0.3 * r)
    O.dt = 1e-6  # 10 um between checks at 1 m/s
    s = O.bodies.append(utils.sphere((mid, r - d, 0), r, material=sphere_mat))
    O.bodies[s].state.blockedDOFs = 'xyzXYZ'
    O.bodies[s].state.vel = (speed, 0, 0)
    if segmented:
        sw = seg.SegmentedWalls((0, 0, 0.1, 0.1), wall_mat, [(s, r)], L, collider, listed=())
    else:
        O.bodies.append(utils.wall(0, axis=1, sense=1, material=wall_mat))
    fn, ft = [], []
    while O.iter * O.dt * speed < distance:
        for _ in range(10):
            O.step()  # (O.run(n, True) waits ~50 ms a call)
        if segmented:
            sw.check()
        f = O.forces.f(s)
        fn.append(f[1])
        ft.append(f[0])
    late = [t / n for t, n in zip(ft, fn)][len(fn) // 10:]  # once sliding
    return min(fn), max(fn), min(late), max(late), (sw.handovers if segmented else 0)


for segmented, label in ((False, 'YADE Wall'), (True, 'segments')):
    print('   sliding 10 mm at 1 m/s, %-10s F_n %.4f..%.4f N, F_t/F_n %.5f..%.5f, %d hand-overs'
          % ((label + ':',) + slide(segmented)))

# 2. affine motion
l_xx, l_yy, strain = 0.5, -0.5, 1e-4
W = H = 0.35
d0 = 20e-6


def affine(kind):
    radii = (0.003, 0.005)
    wall_mat, sphere_mat = scene(0.3 * min(radii))
    rng = random.Random(1)
    spheres = []
    for w in range(4):
        a, b = seg.AXIS[w], 1 - seg.AXIS[w]
        surface = (0.0, W, H, 0.0)[w]
        t = 3 * max(radii)
        while t < (W if b == 0 else H) - 3 * max(radii):
            rr = radii[len(spheres) % 2]
            p = [0.0, 0.0, 0.0]
            p[a] = surface + seg.SENSE[w] * (rr - d0)
            p[b] = t
            i = O.bodies.append(utils.sphere(p, rr, material=sphere_mat))
            O.bodies[i].state.blockedDOFs = 'xyzXYZ'
            O.bodies[i].state.vel = (l_xx * p[0], l_yy * p[1], 0)
            spheres.append((i, rr))
            t += 2 * max(radii) + 1e-3 + rng.uniform(0, 3e-3)
    if kind == 'walls':
        walls = [O.bodies.append(utils.wall(c, axis=seg.AXIS[w], sense=seg.SENSE[w], material=wall_mat))
                 for w, c in enumerate((0.0, W, H, 0.0))]
        O.bodies[walls[seg.RIGHT]].state.vel = (l_xx * W, 0, 0)
        O.bodies[walls[seg.TOP]].state.vel = (0, l_yy * H, 0)
        upkeep = None
    else:
        sw = seg.SegmentedWalls((0, 0, W, H), wall_mat, spheres, segment_length, collider,
                                follows=(kind == 'follows'), listed=range(4))
        sw.set_normal_velocity(seg.RIGHT, l_xx * W)
        sw.set_normal_velocity(seg.TOP, l_yy * H)
        sw.set_rates(l_xx, l_yy)

        def upkeep():
            if O.iter % 100 == 0:
                sw.retile()
            sw.set_rates(l_xx, l_yy)
            sw.check()
    steps = int(round(strain / abs(l_yy) / O.dt))
    while O.iter < steps:
        for _ in range(10):
            O.step()
        if upkeep:
            upkeep()
    # per wall: normal and tangential force of the particles on it, and its contacts' mobilisation
    rows = []
    for w in range(4):
        ids = [walls[w]] if kind == 'walls' else sw.ids[w]
        a, b = seg.AXIS[w], 1 - seg.AXIS[w]
        fn = -seg.SENSE[w] * sum(O.forces.f(i)[a] for i in ids)
        ft = sum(O.forces.f(i)[b] for i in ids)
        contacts = [i for j in ids for i in O.interactions.withBody(j) if i.isReal]
        sliding = sum(1 for i in contacts if i.phys.shearForce.norm() >= 0.999 * mu * i.phys.normalForce.norm())
        mobilised = sum(i.phys.shearForce.norm() for i in contacts) / (mu * sum(i.phys.normalForce.norm() for i in contacts))
        rows.append((fn, ft, len(contacts), sliding, mobilised))
    return rows, ((sw.handovers, sw.rebuilds) if kind != 'walls' else None)


print('2. affine motion to a strain of %g, mu_wall %g (per wall: F_t/(mu F_n) of the wall, sum |F_t|/(mu sum F_n) '
      'of its contacts, sliding contacts)' % (strain, mu))
for kind, label in (('walls', 'YADE Walls (at rest along themselves)'), ('fixed', 'segments at rest'),
                    ('follows', 'segments following the field')):
    rows, handovers = affine(kind)
    print('   %s, %.1f mm segments:' % (label, segment_length * 1e3) if kind != 'walls' else '   %s:' % label)
    for name, (fn, ft, n, sliding, mobilised) in zip(('bottom', 'right', 'top', 'left'), rows):
        print('     %-6s F_n %8.1f N  F_t/(mu F_n) %+.4f  sum|F_t|/(mu sum F_n) %.4f  sliding %d/%d'
              % (name, fn, ft / (mu * fn), mobilised, sliding, n))
    if kind != 'walls':
        print('     hand-overs between segments: %d (%d collider rebuilds)' % handovers)
