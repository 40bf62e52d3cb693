# The four walls of a YADE biaxial box as rows of short rigid segments, so that each wall's
# SURFACE can move along the wall with the sample's affine field (biax's
# box.wall_surface = "follows_sample"): a YADE Wall has one velocity, a row of segments has one
# per segment. Used by yade_biaxial.py (wall_surface=follows_sample) and check_segments.py.
#
# Each segment is a thin Box behind the wall's surface. It moves normally with its wall and,
# tangentially, with the affine field at its centre: v_x = l_xx (x_c - x0) on the bottom and
# top walls, v_y = l_yy (y_c - y0) on the left and right walls, zero at the box's fixed
# bottom-left corner (x0, y0); `follows=False` keeps the surfaces at rest (biax's "fixed").
#
# Why these choices:
#  - a Box-Sphere contact (Ig2_Box_Sphere_ScGeom) sets radius1 = radius2 = the sphere's radius,
#    as a Wall-Sphere one does, so the Mindlin law sees the same R* = R/2 and the script's wall
#    material (E_w, calibrated on Walls to biax's flat-wall force) gives biax's force on a
#    segment too (check_segments.py measures it);
#  - where two segments meet, a sphere over one of them also touches its neighbour's corner
#    (within sqrt(2 R overlap) of the junction, ~0.5-0.9 mm at the platens' loads): up to twice
#    the force, and a tilted normal that pushes spheres off the junctions (a corrugation: a
#    tangential force that friction does not control). So neighbouring segments carry
#    alternating mask bits, and each sphere carries the bit of the segment under its centre:
#    the collider never pairs it with either neighbour;
#  - check() keeps the bits current (every 10 steps: meanwhile a wall sphere moves < 0.1 um
#    relative to a following surface, a few um along one at rest, against a junction band of
#    ~500 um) and hands a sphere's contact over to the next segment, with its shear force, when
#    its centre has crossed a junction (by 1/1000 of a segment, so that a sphere sitting on a
#    junction does not flip back and forth). YADE's InteractionContainer.erase only turns a
#    contact into a potential one, which InteractionLoop (blind to masks) makes real again as
#    soon as it touches: the old pair is removed for good by erasing every potential
#    interaction and having the collider rebuild them from scratch (a full sort, ~ms), which
#    only happens on a check with a hand-over;
#  - the segments are re-spaced and re-sized to tile the current wall (retile) every 100
#    steps: in between they drift apart or together by < 0.01 um, and with the mask bits a
#    sliver of gap or overlap changes no contact;
#  - one segment beyond each end of a wall, so that the corners stay covered while the walls
#    move between re-tilings.
import math

from yade import *  # noqa: F401,F403 (O, Box, ... in an imported module)
from yade import utils
from yade.minieigenHP import Vector3

BOTTOM, RIGHT, TOP, LEFT = range(4)
# normal axis and the sign of the inward normal along it, for bottom, right, top, left
AXIS = (1, 0, 1, 0)
SENSE = (1, -1, -1, 1)
SPHERE_BIT = 1  # spheres meet spheres through this bit; segments never carry it
HYSTERESIS = 1e-3  # of a segment's length: how far past a junction a centre goes before its hand-over


class SegmentedWalls:
    def __init__(self, box, material, spheres, segment_length, collider, follows=True, listed=(RIGHT,)):
        """box = (x0, y0, x1, y1) m; spheres = [(id, radius)]; segment_length m (the target:
        each wall gets round(span / segment_length) segments, stretched with the wall);
        collider: the InsertionSortCollider in O.engines (with Bo1_Box_Aabb); listed: the walls
        whose contacts check() lists for stiffness() (the servo's)."""
        x0, y0, x1, y1 = box
        self.follows = follows
        self.collider = collider
        self.listed = listed
        self.origin = (x0, y0)  # the affine field is zero at the fixed bottom-left corner
        self.spheres = list(spheres)
        self.radius = dict(spheres)
        r_max = max(self.radius.values())
        self.half_thickness = 0.5 * min(self.radius.values())
        self.half_depth = r_max  # along z: covers the spheres' plane z = 0 with room to spare
        self.rates = [0.0, 0.0]  # 1/s: l_xx (along the bottom and top walls), l_yy (along the side walls)
        self.normal_velocity = [0.0] * 4  # m/s along +x or +y
        surface = (y0, x1, y1, x0)
        self.ids, self.inner, self.tangential = [], [], []
        self.wall_of = {}
        for w in range(4):
            a, b = AXIS[w], 1 - AXIS[w]
            lo, hi = (x0, x1) if b == 0 else (y0, y1)
            n = max(2, int(round((hi - lo) / segment_length)))
            length = (hi - lo) / n
            ids = []
            for k in range(n + 2):
                centre = [0.0, 0.0, 0.0]
                centre[a] = surface[w] - SENSE[w] * self.half_thickness
                centre[b] = lo + (k - 0.5) * length
                extents = [0.0, 0.0, self.half_depth]
                extents[a] = self.half_thickness
                extents[b] = 0.5 * length
                i = O.bodies.append(utils.box(centre, extents, fixed=True, material=material, mask=self.bit(w, k)))
                ids.append(i)
                self.wall_of[i] = w
            self.ids.append(ids)
            self.inner.append(n)
            self.tangential.append([0.0] * (n + 2))
        # the segment under each sphere's centre, per wall
        self.assigned = [dict() for _ in range(4)]
        self.near = [[] for _ in range(4)]
        self.contacts = [[] for _ in range(4)]
        self.handovers = 0
        self.rebuilds = 0
        for sid, _ in self.spheres:
            for w in range(4):
                self.assigned[w][sid] = self.covering(w, O.bodies[sid].state.pos[1 - AXIS[w]])
            O.bodies[sid].mask = self.mask(sid)
        self.refresh_near(4 * r_max)

    @staticmethod
    def bit(w, k):
        return 1 << (1 + 2 * w + k % 2)

    def mask(self, sid):
        return SPHERE_BIT | sum(self.bit(w, self.assigned[w][sid]) for w in range(4))

    def surface(self, w):
        return O.bodies[self.ids[w][0]].state.pos[AXIS[w]] + SENSE[w] * self.half_thickness

    def box(self):
        return self.surface(LEFT), self.surface(BOTTOM), self.surface(RIGHT), self.surface(TOP)

    def span(self, w):
        # the wall's extent along itself: between the walls across its ends
        return (self.surface(LEFT), self.surface(RIGHT)) if AXIS[w] == 1 else (self.surface(BOTTOM), self.surface(TOP))

    def grid(self, w):
        # (centre of the first inner segment, pitch) along wall w, from the segments' current
        # centres (they drift between re-tilings)
        ids, n, b = self.ids[w], self.inner[w], 1 - AXIS[w]
        c1 = O.bodies[ids[1]].state.pos[b]
        return c1, (O.bodies[ids[n]].state.pos[b] - c1) / (n - 1)

    def covering(self, w, t, grid=None, old=None):
        # index of the segment whose extent holds coordinate t along wall w; with `old`, that
        # one until t is HYSTERESIS past its ends
        c1, pitch = grid or self.grid(w)
        u = (t - c1) / pitch + 1.5  # segment k covers [k, k + 1)
        k = min(self.inner[w] + 1, max(0, int(math.floor(u))))
        if old is not None and k != old and old - HYSTERESIS < u < old + 1 + HYSTERESIS:
            return old
        return k

    def set_rates(self, l_xx, l_yy):
        self.rates = [l_xx, l_yy]
        for w in range(4):
            self._apply_velocities(w, tangential=True)

    def set_normal_velocity(self, w, v):
        # v along +x (side walls) or +y (bottom, top), m/s
        self.normal_velocity[w] = v
        self._apply_velocities(w, tangential=False)

    def _apply_velocities(self, w, tangential):
        a, b = AXIS[w], 1 - AXIS[w]
        tv = self.tangential[w]
        if tangential:
            rate = self.rates[b] if self.follows else 0.0
            for k, i in enumerate(self.ids[w]):
                tv[k] = rate * (O.bodies[i].state.pos[b] - self.origin[b])
        v = [0.0, 0.0, 0.0]
        v[a] = self.normal_velocity[w]
        for k, i in enumerate(self.ids[w]):
            v[b] = tv[k]
            O.bodies[i].state.vel = Vector3(v[0], v[1], v[2])

    def retile(self):
        # re-space and re-size every wall's segments to tile its current extent
        spans = [self.span(w) for w in range(4)]
        for w in range(4):
            b = 1 - AXIS[w]
            lo, hi = spans[w]
            length = (hi - lo) / self.inner[w]
            for k, i in enumerate(self.ids[w]):
                body = O.bodies[i]
                p = body.state.pos
                p[b] = lo + (k - 0.5) * length
                body.state.pos = p
                e = body.shape.extents
                e[b] = 0.5 * length
                body.shape.extents = e
            self._apply_velocities(w, tangential=True)

    def refresh_near(self, margin):
        # the spheres within margin (m) of each wall's surface: the only ones whose segment can
        # change before the next refresh
        for w in range(4):
            a, s = AXIS[w], self.surface(w)
            self.near[w] = [sid for sid, r in self.spheres
                            if SENSE[w] * (O.bodies[sid].state.pos[a] - s) < r + margin]
        self.check()

    def check(self):
        # hand over the spheres whose centre crossed a junction, then list the servo's contacts
        moves = []
        for w in range(4):
            b = 1 - AXIS[w]
            assigned, grid = self.assigned[w], self.grid(w)
            for sid in self.near[w]:
                old = assigned[sid]
                k = self.covering(w, O.bodies[sid].state.pos[b], grid, old)
                if k != old:
                    moves.append((sid, w, k))
        for sid, w, k in moves:
            self._hand_over(sid, w, k)
        if moves:
            # the old pairs are potential interactions now: drop every potential one and let
            # the collider make those the masks allow (it would not see pairs whose bounds
            # already overlap)
            O.interactions.eraseNonReal()
            self.collider.doSort = True
            self.collider()
            self.rebuilds += 1
        for w in self.listed:
            self.contacts[w] = [i for seg in self.ids[w] for i in O.interactions.withBody(seg) if i.isReal]

    def _hand_over(self, sid, w, k):
        old = self.ids[w][self.assigned[w][sid]]
        new = self.ids[w][k]
        self.assigned[w][sid] = k
        O.bodies[sid].mask = self.mask(sid)
        shear = None
        have_new = False
        # every pair with this wall's segments but the new one, potential ones too: one the
        # collider made while the sphere carried the other bit would turn into a corner contact
        for i in O.interactions.withBodyAll(sid):
            other = i.id1 if i.id2 == sid else i.id2
            if self.wall_of.get(other) != w:
                continue
            if other == new:
                have_new = True
                continue
            if other == old and i.isReal and i.geom.penetrationDepth > 0:
                shear = (Vector3(i.phys.shearElastic), Vector3(i.phys.shearForce))
            O.interactions.erase(i.id1, i.id2)
        if shear is not None and not have_new:
            # the contact goes on, on the next segment: the same overlap and shear force
            i = utils.createInteraction(new, sid)
            if i.isReal and i.geom.penetrationDepth > 0:
                i.phys.shearElastic, i.phys.shearForce = shear
        self.handovers += 1

    def forces(self, w):
        # (compressive normal force, tangential force along +x or +y) of the particles on wall w, N
        a, b = AXIS[w], 1 - AXIS[w]
        na, nb = [0, 0, 0], [0, 0, 0]
        na[a], nb[b] = 1, 1
        return -SENSE[w] * utils.sumForces(self.ids[w], Vector3(*na)), utils.sumForces(self.ids[w], Vector3(*nb))

    def stiffness(self, w):
        # sum of the normal contact stiffnesses on wall w (contacts listed by the last check())
        return sum(i.phys.kn for i in self.contacts[w] if i.isReal)
