r"""Cutting grown obstacles out of a navigation mesh: a repair round without a new mesh.

``flyable``'s repair rounds grow a few obstacles (or add a few *bumps*) and search again. From
:data:`~flypath.spatial.navmesh.MESH_POLYGONS` polygons on, each round used to triangulate the
whole city again (0.26 s of a 2 km city's 0.49 s per round, 10 s at 8 km). Growing only ever
takes space away: the new search polygons contain the old ones (an offset grows with its
distance; a bump is a new disc), so the new free space is the old one less the grown polygons.
:func:`cut` makes that mesh from the old one:

1. the triangles that meet a grown polygon (found through the mesh's own grid of triangles,
   then shapely's exact ``intersects``: touching counts) are taken out: the *hole*;
2. the hole's boundary edges and the grown polygons' edges, cut where they cross (GEOS's
   noding, as :meth:`NavMesh.build` does), are triangulated by Triangle; of its faces (triangles
   joined across edges that are no constraint) those inside the hole and outside every grown
   polygon are kept;
3. the new triangles are joined to each other and, edge by edge, to the triangles around the
   hole (the hole's boundary is kept vertex for vertex: every edge to a triangle outside must be
   found again, else :func:`cut` returns ``None`` and the caller builds the mesh afresh);
4. the triangle ids are kept: the hole's triangles stay in place, marked dead
   (:attr:`NavMesh.alive`; nothing live is joined to them), the new ones are appended and go
   into a grid of their own (:attr:`NavMesh.extra`, rebuilt from the boxes of all the
   triangles the cuts of this mesh added, a few thousand at most), so the mesh's own grid of
   triangles is shared, not patched; corners and pinches are found again only around the
   hole (its triangles found through the grids, at the cells of its vertices).

Nothing in a cut searches the whole mesh: its cost is the hole's, plus copying the arrays it
appends to and the vertices' pinch lists (a cut of a 2 km city's mesh, 19 000 triangles, took
22 ms when the grid was patched and the triangles renumbered, ~11 ms so; on an 8 km city's,
0.9 million triangles, a cut of one or two obstacles takes ~20 ms, most of it those copies).
The mesh cut from is left as it was.

The result is a triangulation of the same free space as :meth:`NavMesh.build` would make of the
grown polygons, so Polyanya gives the same shortest lengths (tested against fresh builds; the
polylines agree up to ties). Landmarks stay valid: a landmark's distances in the old free space
are lower bounds of those in the smaller one, and the bound of
:meth:`~flypath.spatial.navmesh.NavMesh.polyline` is the triangle inequality in the old free
space (vertices new in the cut have no distances and bound nothing).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import shapely
from numpy.typing import NDArray

from flypath._jit import kernel
from flypath.spatial import visibility as _vis
from flypath.spatial.index import GridIndex
from flypath.spatial.navmesh import (
    NavMesh,
    _corners,
    _extra_grid,
    _faces,
    _noded,
    _triangle_boxes,
    _wall_edges,
)

__all__ = ["cut"]

Float = NDArray[np.float64]
Int = NDArray[np.int64]


def _hole(mesh: NavMesh, grown: shapely.STRtree, boxes: Float
          ) -> tuple[Int, NDArray[np.object_]]:
    """The live triangles that meet a grown polygon (``grown``: a tree of them; closed:
    touching counts), sorted, and their shapely polygons; ``boxes``: the polygons' boxes."""
    cand = _live(mesh, lambda grid: grid.query_boxes(boxes))
    # a triangle whose box meets no grown polygon's box meets no grown polygon
    tv = mesh.verts[mesh.tri[cand]]
    tb = _triangle_boxes(tv)
    near = ((tb[:, None, 0] <= boxes[None, :, 2]) & (tb[:, None, 2] >= boxes[None, :, 0])
            & (tb[:, None, 1] <= boxes[None, :, 3]) & (tb[:, None, 3] >= boxes[None, :, 1])
            ).any(axis=1)
    cand = cand[near]
    polys = shapely.polygons(tv[near])
    meets = np.zeros(polys.shape[0], dtype=bool)
    meets[grown.query(polys, predicate="intersects")[0]] = True
    return cand[meets], polys[meets]


def _in_triangles(pts: Float, triangles: NDArray[np.object_]) -> NDArray[np.bool_]:
    """Per point ``(k, 2)``: strictly inside one of the ``triangles`` (shapely polygons; a
    face's point is never on an edge of the hole's triangles: it is a triangle's centroid, and
    the hole's edges are constraints)."""
    inside = np.zeros(pts.shape[0], dtype=bool)
    at, _ = shapely.STRtree(triangles).query(shapely.points(pts), predicate="within")
    inside[at] = True
    return inside


def _pslg(mesh: NavMesh, ht: Int, b0: Int, b1: Int, wall: NDArray[np.bool_],
          pg: _vis.Polygons, owners: Int) -> tuple[Float, Int, Int, Int]:
    """The plane graph to triangulate: the hole's boundary edges ``b0 -> b1`` (global vertex
    ids; ``wall``: those with no triangle outside) and the grown polygons' rings, noded where
    they cross (as the build does). Only walls and grown rings are noded: an edge with a
    triangle outside the hole meets no grown polygon (else that triangle would be in the
    hole). Returns its vertices (sorted), segments, the vertices' owners, and the hole's vertex
    ids ``hv``."""
    rs = pg.ring_start
    sizes = np.diff(rs)
    ring = np.repeat(np.arange(sizes.shape[0]), sizes)
    kk = np.arange(pg.verts.shape[0])
    nxt = np.where(kk == rs[1:][ring] - 1, rs[:-1][ring], kk + 1)
    poly_of = np.repeat(np.arange(len(pg)), np.diff(pg.poly_ring))[ring]
    hv = np.unique(ht.reshape(-1))
    pts = np.ascontiguousarray(np.vstack([mesh.verts[hv], pg.verts]))
    own = np.concatenate([mesh.owner[hv], owners[poly_of]]).astype(np.int64)
    local = np.searchsorted(hv, np.stack([b0, b1], axis=1))
    raw = np.vstack([local, hv.shape[0] + np.column_stack([kk, nxt])]).astype(np.int64)
    # walls and grown rings may cross, only where their boxes meet another ring's
    walls = np.flatnonzero(wall)
    sel = np.r_[walls, b0.shape[0] + kk]
    may_cross = np.zeros(raw.shape[0], dtype=bool)
    may_cross[sel] = _to_node(pts, raw[sel], ring, walls.shape[0])
    uniq_c, inv = np.unique(pts.view(np.complex128).reshape(-1), return_inverse=True)
    uniq = np.ascontiguousarray(uniq_c.view(np.float64).reshape(-1, 2))
    inv = inv.reshape(-1)
    none = np.iinfo(np.int64).max
    owner_u = np.full(uniq.shape[0], none, dtype=np.int64)
    np.minimum.at(owner_u, inv, np.where(own < 0, none, own))  # the lowest polygon owns it
    owner_u[owner_u == none] = -1
    segs = np.sort(inv[raw], axis=1)
    real = segs[:, 0] != segs[:, 1]
    n = np.int64(uniq.shape[0] + 1)
    key, back = np.unique(segs[real, 0] * n + segs[real, 1], return_inverse=True)
    crossing = np.zeros(key.shape[0], dtype=bool)
    np.logical_or.at(crossing, back.reshape(-1), may_cross[real])
    segs = np.column_stack([key // n, key % n])
    uniq, segs, owner_u = _noded(uniq, segs, owner_u, crossing)
    return uniq, segs, owner_u, hv


@kernel
def _meeting(ring_box, wall_box):  # type: ignore[no-untyped-def]
    """Which grown rings (their boxes ``(R, 4)``) meet another ring's box or a wall's box
    (``(W, 4)``), and which walls meet a ring's box: closed boxes, touching counts."""
    r_n, w_n = ring_box.shape[0], wall_box.shape[0]
    ring = np.zeros(r_n, dtype=np.bool_)
    wall = np.zeros(w_n, dtype=np.bool_)
    for i in range(r_n):
        x0, y0, x1, y1 = ring_box[i, 0], ring_box[i, 1], ring_box[i, 2], ring_box[i, 3]
        for j in range(i + 1, r_n):
            if ring_box[j, 0] <= x1 and ring_box[j, 2] >= x0 and ring_box[j, 1] <= y1 \
                    and ring_box[j, 3] >= y0:
                ring[i] = True
                ring[j] = True
        for k in range(w_n):
            if wall_box[k, 0] <= x1 and wall_box[k, 2] >= x0 and wall_box[k, 1] <= y1 \
                    and wall_box[k, 3] >= y0:
                ring[i] = True
                wall[k] = True
    return ring, wall


def _to_node(pts: Float, src: Int, ring: Int, n_walls: int) -> NDArray[np.bool_]:
    """Per source segment ``src`` ``(k, 2)`` into ``pts`` (the walls first, ``n_walls`` of
    them, then the grown rings' edges, ``ring`` their ring): may it cross another? A wall is an
    edge of the mesh (walls meet only at vertices) and a grown ring is simple, so only a
    wall and a ring, or two rings, can cross: a ring's edges are noded where its box meets
    another ring's or a wall's, a wall where it meets a ring's box."""
    a, b = pts[src[:, 0]], pts[src[:, 1]]
    box = np.column_stack([np.minimum(a, b), np.maximum(a, b)])
    rb = box[n_walls:]
    n_rings = int(ring.max(initial=-1)) + 1
    ring_box = np.column_stack([np.full((n_rings, 2), np.inf), np.full((n_rings, 2), -np.inf)])
    for k, at in enumerate((np.minimum, np.minimum, np.maximum, np.maximum)):
        at.at(ring_box[:, k], ring, rb[:, k])
    r_mark, w_mark = _meeting(ring_box, np.ascontiguousarray(box[:n_walls]))
    return np.concatenate([w_mark, r_mark[ring]])


def _free_faces(uniq: Float, segs: Int, hole_polys: NDArray[np.object_],
                grown: shapely.STRtree) -> tuple[Float, Int, Int, NDArray[np.bool_]]:
    """Triangle's triangulation of the plane graph: vertices, triangles (anticlockwise), their
    neighbours (-1: none) and which are free (their face, triangles joined across edges that
    are no constraint, has the centroid of its largest triangle in the hole, whose triangles
    are ``hole_polys``, and in no grown polygon)."""
    import triangle  # noqa: PLC0415 - a dependency; imported by the mesh's build already

    out = triangle.triangulate({"vertices": uniq, "segments": segs}, "pQn")
    lv = np.ascontiguousarray(out["vertices"], dtype=float)
    lt = np.ascontiguousarray(out["triangles"], dtype=np.int64)
    la = np.ascontiguousarray(np.asarray(out["neighbors"], dtype=np.int64)[:, [2, 0, 1]])
    a, b, c = lv[lt[:, 0]], lv[lt[:, 1]], lv[lt[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    cw = cross < 0
    lt[cw] = lt[cw][:, [0, 2, 1]]
    la[cw] = la[cw][:, [2, 1, 0]]
    face, first = _faces(la, _wall_edges(
        lt, np.ascontiguousarray(out["segments"], dtype=np.int64), lv.shape[0]))
    big = np.full(first.shape[0], -1, dtype=np.int64)
    order = np.lexsort((np.abs(cross), face))
    big[face[order]] = order  # the last (largest) of each face wins
    cen = lv[lt[big]].mean(axis=1)
    in_grown = np.zeros(cen.shape[0], dtype=bool)
    in_grown[grown.query(shapely.points(cen), predicate="intersects")[0]] = True
    free = _in_triangles(cen, hole_polys) & ~in_grown
    return lv, lt, la, free[face]


def _fill(mesh: NavMesh, hole: Int, hole_polys: NDArray[np.object_], grown: shapely.STRtree,
          pg: _vis.Polygons, owners: Int) -> tuple[Float, Int, Int, Int, Int] | None:
    """Triangulate the hole less the grown polygons. Returns the vertices after the cut
    (old ones first), the new vertices' owners, the new triangles ``(k, 3)`` (global vertex
    ids, anticlockwise), their adjacency ``(k, 3)`` among themselves (-1: none), and per new
    triangle edge the old triangle across it (-1: none); ``None`` where the hole's boundary
    did not come back edge for edge."""
    tri, adj, verts = mesh.tri, mesh.adj, mesh.verts
    in_hole = np.zeros(tri.shape[0] + 1, dtype=bool)
    in_hole[hole] = True
    ht = tri[hole]
    ha = adj[hole]
    bt, bk = np.nonzero(~in_hole[ha])  # the hole's boundary edges (the last slot: -1)
    b0, b1 = ht[bt, bk], ht[bt, (bk + 1) % 3]
    outside = ha[bt, bk]
    uniq, segs, owner_u, hv = _pslg(mesh, ht, b0, b1, outside < 0, pg, owners)
    lv, lt, la, keep = _free_faces(uniq, segs, hole_polys, grown)
    # local vertices -> global ids: the hole's own vertices by position, the rest appended
    lc = lv.view(np.complex128).reshape(-1)
    hc = np.ascontiguousarray(verts[hv]).view(np.complex128).reshape(-1)
    order_h = np.argsort(hc)
    at = np.clip(np.searchsorted(hc[order_h], lc), 0, hc.shape[0] - 1)
    known = hc[order_h][at] == lc
    used = np.zeros(lv.shape[0], dtype=bool)
    used[lt[keep].reshape(-1)] = True
    fresh = used & ~known
    gid = np.where(known, hv[order_h][at], -1)
    gid[fresh] = verts.shape[0] + np.arange(int(fresh.sum()))
    lown = np.concatenate([owner_u, np.full(lv.shape[0] - owner_u.shape[0], -1)])
    new_verts = np.vstack([verts, lv[fresh]])
    keep_id = np.full(lt.shape[0] + 1, -1, dtype=np.int64)
    keep_id[:-1][keep] = np.arange(int(keep.sum()))
    nt = gid[lt[keep]]
    na = keep_id[la[keep]]
    # edges to the triangles around the hole, found again by their two vertices
    big_n = np.int64(new_verts.shape[0] + 1)
    nkey = np.minimum(nt, nt[:, [1, 2, 0]]) * big_n + np.maximum(nt, nt[:, [1, 2, 0]])
    border = outside >= 0
    bkey = (np.minimum(b0, b1) * big_n + np.maximum(b0, b1))[border]
    bout = outside[border]
    so = np.argsort(bkey)
    bkey, bout = bkey[so], bout[so]
    if not bkey.shape[0]:
        return new_verts, lown[fresh].astype(np.int64), nt, na, np.full(na.shape, -1)
    pos = np.clip(np.searchsorted(bkey, nkey), 0, bkey.shape[0] - 1)
    hit = (na < 0) & (bkey[pos] == nkey)
    if int(hit.sum()) != bkey.shape[0] or np.unique(nkey[hit]).shape[0] != bkey.shape[0]:
        return None  # the hole's boundary did not come back edge for edge
    return new_verts, lown[fresh].astype(np.int64), nt, na, np.where(hit, bout[pos], -1)


def cut(mesh: NavMesh, polys: _vis.Polygons, owners: Int) -> NavMesh | None:
    """``mesh`` less the polygons ``polys`` (``owners``: the polygon number each stands for in
    the mesh's ``owner``; see the module docstring). ``None`` where the cut could not keep
    the boundary of what it re-triangulated (the caller builds a mesh afresh)."""
    pg = _vis.as_polygons(polys)
    if not len(pg):
        return mesh
    grown = shapely.STRtree(pg.geoms())
    hole, hole_polys = _hole(mesh, grown, pg.boxes)
    if not hole.shape[0]:
        return mesh
    filled = _fill(mesh, hole, hole_polys, grown, pg, np.asarray(owners, dtype=np.int64))
    if filled is None:
        return None
    verts, owner_new, nt, na, across = filled
    assert mesh.alive is not None
    t = mesh.tri.shape[0]
    alive = np.concatenate([mesh.alive, np.ones(nt.shape[0], dtype=bool)])
    alive[hole] = False
    tri = np.ascontiguousarray(np.vstack([mesh.tri, nt]))
    adj = np.vstack([mesh.adj, np.where(across >= 0, across, np.where(na >= 0, na + t, -1))])
    adj[hole] = -1  # dead: nothing is joined to them, and they to nothing
    # the old triangles' edges into the hole: to the new triangle across, found in `across`
    k_new = np.nonzero(across >= 0)
    adj[across[k_new], _slot(mesh.tri, across[k_new], nt[k_new[0]], k_new[1])] = \
        t + k_new[0]
    adj = np.ascontiguousarray(adj)
    boxes = np.vstack([mesh.extra_boxes, _triangle_boxes(verts[nt])])
    extra = _extra_grid(boxes, mesh.index, mesh.lo, mesh.hi)
    out = replace(mesh, verts=np.ascontiguousarray(verts), tri=tri, adj=adj, alive=alive,
                  owner=np.concatenate([mesh.owner, owner_new]).astype(np.int64),
                  extra_boxes=boxes, extra=extra)
    affected = np.unique(np.concatenate([mesh.tri[hole].reshape(-1), nt.reshape(-1)]))
    corner, pinch_at, pinch_tri, fan = _corners_after(mesh, out, affected)
    return replace(out, corner=corner, pinch_at=pinch_at, pinch_tri=pinch_tri,
                   fan=max(mesh.fan, fan))


def _live(mesh: NavMesh, ask: Callable[[GridIndex], Int]) -> Int:
    """The live triangles of ``mesh`` that ``ask`` finds in its two grids (the one it was built
    with, and the one of the triangles its cuts added)."""
    assert mesh.extra is not None and mesh.alive is not None
    ids = np.concatenate([ask(mesh.index), mesh.extra_from + ask(mesh.extra)])
    return ids[mesh.alive[ids]]


def _corners_after(mesh: NavMesh, out: NavMesh, affected: Int
                   ) -> tuple[NDArray[np.bool_], Int, Int, int]:
    """:func:`~flypath.spatial.navmesh._corners` of the cut mesh ``out`` (of ``mesh``), found
    again only for the ``affected`` vertices (those of the hole's and the new triangles: every
    other vertex has the same triangles around it); and the most triangles around one of them."""
    verts, tri, adj = out.verts, out.tri, out.adj
    nv = verts.shape[0]
    mark = np.zeros(nv, dtype=bool)
    mark[affected] = True
    # a triangle is registered in every cell its box meets: those with a corner at an
    # affected vertex are in that vertex's cell
    cand = _live(out, lambda grid: grid.query_points(verts[affected]))
    sub = cand[mark[tri[cand]].any(axis=1)]  # every triangle around an affected vertex
    vs, local = np.unique(tri[sub], return_inverse=True)  # their vertices, numbered here
    c_loc, pa_loc, pt_sub = _corners(verts[vs], local.reshape(-1, 3), adj[sub])
    c_sub = np.zeros(nv, dtype=bool)
    c_sub[vs] = c_loc
    corner = np.concatenate([mesh.corner, np.zeros(nv - mesh.corner.shape[0], dtype=bool)])
    corner[affected] = c_sub[affected]
    old_v = np.repeat(np.arange(mesh.pinch_at.shape[0] - 1, dtype=np.int64),
                      np.diff(mesh.pinch_at))
    stay = ~mark[old_v]
    new_v = np.repeat(vs, np.diff(pa_loc))
    take = mark[new_v]
    pv = np.concatenate([old_v[stay], new_v[take]])
    pt = np.concatenate([mesh.pinch_tri[stay], sub[pt_sub[take]]])
    order = np.argsort(pv, kind="stable")
    pinch_at = np.zeros(nv + 1, dtype=np.int64)
    np.cumsum(np.bincount(pv, minlength=nv), out=pinch_at[1:])
    fan = int(np.bincount(local.reshape(-1)).max(initial=0)) + 1
    return corner, pinch_at, np.ascontiguousarray(pt[order]).astype(np.int64), fan


def _slot(tri: Int, t: Int, nt: Int, k: Int) -> Int:
    """Per pair: the edge slot of old triangle ``t`` that is edge ``k`` of new triangle ``nt``
    (the same two vertices, the other way round)."""
    a = nt[np.arange(k.shape[0]), k]
    rows = tri[t]
    # old edge j runs rows[j] -> rows[j + 1]; across from new edge a -> b it runs b -> a
    return np.argmax(rows[:, [1, 2, 0]] == a[:, None], axis=1).astype(np.int64)
