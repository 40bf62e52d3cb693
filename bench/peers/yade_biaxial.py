# The biax biaxial shear of one packing, run again in YADE (Debian's `yade`, 2023.02a): the same
# disks at the same positions in the same box at the start of shear, the same contact law, masses,
# time step, wall motion and servo, and YADE's own local damping (NewtonIntegrator, on absolute
# velocities as in every aperiodic YADE run). It writes a history.csv whose columns match the
# ones biax compares (eps_s, eps_v, q/p from the walls and from the Love-Weber interior stress,
# r_m) so that bench/peers/compare.py can put the two side by side.
#
#   yade -n -x bench/peers/yade_biaxial.py BIAX_RUN_DIR OUT_DIR [key=value ...]
#
# BIAX_RUN_DIR is a finished `biax simulate` run of disks (its snapshots/state_eps_s_000.0.csv
# and summary.json). Keys: wall_friction (default: the run's), damping (the run's),
# rate_factor (1: the run's axial strain rate), final_eps_s (the run's), wall_surface (fixed,
# the default, or follows_sample: biax's box.wall_surface), segment_mm (2.5: the segments of
# the walls with follows_sample), segmented (0; 1: segmented walls for fixed too, whose
# surfaces then stay at rest: a check of the segmentation). Threads: yade -j N.
#
# How the models are made to agree (checked by bench/peers/README.md's contact test):
#  - biax's 2D Hertz law is PFC's, which is the Hertz sphere law: F = 4/3 G/(1-nu) sqrt(R*) d^1.5,
#    the same as YADE's Mindlin law for two spheres of the same material;
#  - a biax wall is flat (R* = R); YADE takes a wall contact as against an equal sphere
#    (R* = R/2), so the wall material is made stiffer, E_w = (1+nu) G / (1/sqrt(2) - 1/2), which
#    gives exactly biax's wall force;
#  - a biax particle is a prism of thickness t (1 m): each sphere's density is scaled so that its
#    mass is the prism's (its moment of inertia is then 0.8 of the prism's: 2/5 against 1/2 m r^2);
#  - spheres are held in the plane (blockedDOFs 'zXY');
#  - the top wall moves down at the run's axial strain rate x h0; the right wall is servo-
#    controlled to sigma3 as biax's is: v = alpha (F_target - F) / (k dt) every step, with
#    integral action every 10 steps (gain 0.2);
#  - wall_surface=follows_sample: a YADE Wall has one velocity, so each wall is a row of short
#    thin boxes (yade_segments.py) that move normally with the wall and along it with the
#    sample's affine field at their centres, as biax's wall surfaces do during shear: zero at
#    the fixed bottom-left corner, l_xx = the box's lateral strain rate smoothed over ~200 steps
#    (updated every 10 as biax does) along the bottom and top, l_yy = -v_top / H along the
#    sides. A box contact has a Wall contact's R* (check_segments.py: the same force at the
#    same overlap), the servo's force and stiffness sum over the right wall's segments.
import csv
import json
import math
import os
import sys
import time

from yade import utils

# (yade runs this with its own __file__: the script is the argument that ends in .py)
sys.path.insert(0, os.path.dirname(os.path.abspath(next(a for a in sys.argv if a.endswith('.py')))))
import yade_segments as seg  # noqa: E402

peer_args = [a for a in sys.argv[1:] if not a.endswith('.py')]
if len(peer_args) < 2:
    sys.exit("usage: yade -n -x yade_biaxial.py BIAX_RUN_DIR OUT_DIR [key=value ...]")
run_dir, out_dir = peer_args[0], peer_args[1]
peer_opts = dict(a.split('=', 1) for a in peer_args[2:])
os.makedirs(out_dir, exist_ok=True)

summary = json.load(open(os.path.join(run_dir, 'summary.json')))
nested = summary['configuration']
conf = {section + '.' + key: value for section, keys in nested.items() for key, value in keys.items()}
G = conf['material.shear_modulus']
nu = conf['material.poisson_ratio']
rho = conf['material.density']
t = conf['material.thickness']
mu = conf['material.friction']
mu_wall = float(peer_opts.get('wall_friction', conf['material.wall_friction']))
alpha = float(peer_opts.get('damping', conf['material.damping']))
sigma3 = conf['loading.sigma3']
rate = summary['axial_strain_rate'] * float(peer_opts.get('rate_factor', 1.0))
final_eps_s = float(peer_opts.get('final_eps_s', conf['loading.final_shear_strain']))
wall_surface = peer_opts.get('wall_surface', 'fixed')
if wall_surface not in ('fixed', 'follows_sample'):
    sys.exit("yade_biaxial.py: wall_surface must be fixed or follows_sample")
segmented = wall_surface == 'follows_sample' or peer_opts.get('segmented', '0') == '1'
segment_length = float(peer_opts.get('segment_mm', 2.5)) * 1e-3
x0, y0, x1, y1 = summary['shear_start_box_m']
dt = summary['time_step']

E = 2 * G * (1 + nu)
E_wall = (1 + nu) * G / (1 / math.sqrt(2) - 0.5)
wall_mat = O.materials.append(FrictMat(young=E_wall, poisson=nu, density=rho, frictionAngle=math.atan(mu_wall)))
materials = {}


def sphere_material(r):
    # a sphere of the prism's mass: rho_s 4/3 pi r^3 = rho pi r^2 t
    key = round(r * 1e9)
    if key not in materials:
        materials[key] = O.materials.append(
            FrictMat(young=E, poisson=nu, density=rho * 0.75 * t / r, frictionAngle=math.atan(mu)))
    return materials[key]


particles = []
with open(os.path.join(run_dir, 'snapshots', 'state_eps_s_000.0.csv')) as f:
    for row in csv.DictReader(f):
        if int(row['corners']) != 0:
            sys.exit("yade_biaxial.py: disks only (a polygon run was given)")
        r = float(row['inscribed_radius'])
        b = utils.sphere((float(row['x']), float(row['y']), 0), r, material=sphere_material(r))
        b.state.blockedDOFs = 'zXY'
        particles.append((O.bodies.append(b), int(row['size'])))
h0, w0 = y1 - y0, x1 - x0
collider = InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Box_Aabb()],
                                 verletDist=0.3 * min(r for r in [O.bodies[i].shape.radius for i, _ in particles]))
if segmented:
    walls = seg.SegmentedWalls((x0, y0, x1, y1), wall_mat, [(i, O.bodies[i].shape.radius) for i, _ in particles],
                               segment_length, collider, follows=(wall_surface == 'follows_sample'))
else:
    bottom = O.bodies.append(utils.wall(y0, axis=1, sense=1, material=wall_mat))
    top = O.bodies.append(utils.wall(y1, axis=1, sense=-1, material=wall_mat))
    left = O.bodies.append(utils.wall(x0, axis=0, sense=1, material=wall_mat))
    right = O.bodies.append(utils.wall(x1, axis=0, sense=-1, material=wall_mat))

O.engines = [
    ForceResetter(),
    collider,
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys()], [Law2_ScGeom_MindlinPhys_Mindlin()]),
    NewtonIntegrator(damping=alpha, gravity=(0, 0, 0)),
    PyRunner(command='servo()', iterPeriod=1, label='servo_runner'),
    PyRunner(command='rotations()', iterPeriod=500),
]
if segmented:
    O.engines = O.engines + [PyRunner(command='segments_upkeep()', iterPeriod=10)]
O.dt = dt

servo_state = {'integral': 0.0, 'steps': 0, 'target': sigma3 * h0 * t, 'samples': 0,
               'sum': [0.0] * 8}
relaxation = conf['loading.servo_relaxation']


def wall_forces():
    # compressive normal force on each wall: bottom, right, top, left; then the tangential force
    # on each (along +x on the bottom and top, +y on the sides)
    if segmented:
        f = [walls.forces(w) for w in range(4)]
        return tuple(n for n, _ in f) + tuple(t for _, t in f)
    fb, fr, ft, fl = (O.forces.f(i) for i in (bottom, right, top, left))
    return (-fb[1], fr[0], ft[1], -fl[0], fb[0], fr[1], ft[0], fl[1])


def box():
    if segmented:
        return walls.box()
    return O.bodies[left].state.pos[0], O.bodies[bottom].state.pos[1], O.bodies[right].state.pos[0], O.bodies[top].state.pos[1]


def servo():
    bx0, by0, bx1, by1 = box()
    forces = wall_forces()
    f_right = forces[1]
    s = servo_state
    if s['steps'] % 10 == 0:
        want = sigma3 * (by1 - by0) * t
        s['integral'] += 0.2 * (want - f_right)
        s['target'] = want + s['integral']
    s['steps'] += 1
    if segmented:
        k = walls.stiffness(seg.RIGHT)
    else:
        k = sum(i.phys.kn for i in O.interactions.withBody(right) if i.isReal)
    speed_cap = max(4.0 * rate * h0, 0.002 * 0.5 * 2 * min_radius / dt)
    v = speed_cap if k <= 0 else relaxation * (s['target'] - f_right) / (k * O.dt)
    v = max(-speed_cap, min(speed_cap, v))
    # positive v pushes inward (-x)
    if segmented:
        walls.set_normal_velocity(seg.RIGHT, -v)
    else:
        O.bodies[right].state.vel = (-v, 0, 0)
    for n in range(8):
        s['sum'][n] += forces[n]
    s['samples'] += 1


upkeep = {'width': w0, 'time': 0.0, 'l_xx': 0.0, 'checks': 0}


def segments_upkeep():
    # every 10 steps, as biax's shear chunks: the lateral rate of the last 10 steps into the
    # smoothed l_xx (over ~200 steps), the surfaces' rates for the next 10, the hand-overs
    u = upkeep
    bx0, by0, bx1, by1 = box()
    W, H = bx1 - bx0, by1 - by0
    if O.time > u['time']:
        chunk_rate = (W - u['width']) / (O.time - u['time']) / u['width']
        u['l_xx'] += (10.0 / 200.0) * (chunk_rate - u['l_xx'])
    u['width'], u['time'] = W, O.time
    u['checks'] += 1
    if u['checks'] % 10 == 0:
        walls.retile()
    walls.set_rates(u['l_xx'], -rate * h0 / H)
    if u['checks'] % 50 == 0:
        walls.refresh_near(4 * max_radius)
    else:
        walls.check()


rotation = {i: 0.0 for i, _ in particles}
last_angle = {}


def z_angle(i):
    axis, angle = O.bodies[i].state.ori.toAxisAngle()
    return angle * (1 if axis[2] >= 0 else -1)


def rotations():
    for i, _ in particles:
        a = z_angle(i)
        d = a - last_angle[i]
        d = (d + math.pi) % (2 * math.pi) - math.pi
        rotation[i] += d
        last_angle[i] = a


def love_weber(area):
    sxx = syy = sxy = 0.0
    for i in O.interactions:
        if not i.isReal:
            continue
        force = i.phys.normalForce + i.phys.shearForce  # on id2
        b1, b2 = O.bodies[i.id1], O.bodies[i.id2]
        if isinstance(b1.shape, (Wall, Box)):
            # the wall's force on the particle is `force`; as in biax: f on the wall x (contact - centroid)
            l = i.geom.contactPoint - b2.state.pos
            f = -force
        else:
            l = b2.state.pos - b1.state.pos
            f = force
        sxx += f[0] * l[0]
        syy += f[1] * l[1]
        sxy += f[0] * l[1]
    v = area * t
    return sxx / v, syy / v, sxy / v


min_radius = min(O.bodies[i].shape.radius for i, _ in particles)
max_radius = max(O.bodies[i].shape.radius for i, _ in particles)
if segmented:
    walls.set_normal_velocity(seg.TOP, -rate * h0)
else:
    O.bodies[top].state.vel = (0, -rate * h0, 0)
for i, _ in particles:
    last_angle[i] = 0.0
O.step()
for i, _ in particles:
    last_angle[i] = z_angle(i)

columns = ['step', 'time', 'eps_1', 'eps_3', 'eps_v', 'eps_s', 'sigma_1', 'sigma_3', 'p', 'q', 'q_over_p',
           'sigma_bottom', 'sigma_left', 'lw_sigma_xx', 'lw_sigma_yy', 'lw_q_over_p', 'r_m', 'unbalanced_force',
           # the walls' tangential over normal force (friction mobilised on the whole wall: mu_wall at most)
           'shear_bottom', 'shear_right', 'shear_top', 'shear_left']
rows = []
start = time.time()
history_interval = 0.005
next_row = 0.0
chunk = 200
while True:
    bx0, by0, bx1, by1 = box()
    H, W = by1 - by0, bx1 - bx0
    eps_1, eps_3 = (h0 - H) / h0, (w0 - W) / w0
    eps_s = eps_1 - eps_3
    if eps_s >= next_row - 1e-12 or eps_s >= final_eps_s:
        s = servo_state
        n = max(1, s['samples'])
        mean = [v / n for v in s['sum']] if s['samples'] else list(wall_forces())
        s['sum'], s['samples'] = [0.0] * 8, 0
        s1, s3 = mean[2] / (W * t), mean[1] / (H * t)
        lxx, lyy, lxy = love_weber(W * H)
        p, q = 0.5 * (s1 + s3), s1 - s3
        rm = sum(abs(v) for v in rotation.values()) / len(rotation) * 180 / math.pi
        rows.append([O.iter, O.time, eps_1, eps_3, eps_1 + eps_3, eps_s, s1, s3, p, q, q / p if p > 0 else 0,
                     mean[0] / (W * t), mean[3] / (H * t), lxx, lyy, (lyy - lxx) / (0.5 * (lxx + lyy)), rm,
                     utils.unbalancedForce()] + [mean[4 + k] / mean[k] if mean[k] > 0 else 0 for k in range(4)])
        print('eps_s %.4f  q/p walls %.3f  LW %.3f  r_m %.1f  %.0f s' % (eps_s, rows[-1][10], rows[-1][15], rm,
                                                                      time.time() - start), flush=True)
        while next_row <= eps_s + 1e-12:
            next_row += history_interval
        if eps_s >= final_eps_s:
            break
    O.run(chunk, True)

with open(os.path.join(out_dir, 'history.csv.tmp'), 'w', newline='') as f:
    w = csv.writer(f)
    w.writerow(columns)
    w.writerows(rows)
os.replace(os.path.join(out_dir, 'history.csv.tmp'), os.path.join(out_dir, 'history.csv'))
extra = {}
if segmented:
    extra = {'segments_per_wall': walls.inner, 'segment_handovers': walls.handovers,
             'collider_rebuilds': walls.rebuilds}
json.dump({'biax_run': os.path.abspath(run_dir), 'options': peer_opts, 'wall_friction': mu_wall, 'damping': alpha,
           'wall_surface': wall_surface, 'segmented_walls': segmented, **extra,
           'axial_strain_rate': rate, 'time_step': dt, 'particles': len(particles), 'steps': O.iter,
           'seconds': time.time() - start},
          open(os.path.join(out_dir, 'summary.json'), 'w'), indent=2)
print('wrote', out_dir)
