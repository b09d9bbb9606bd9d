"""Exact paths through the components of a θ-slab certification (`slab_sets.Slabs`): a
route inside one component (its constrained Delaunay triangles), a chain of U or T
components, a chain of exact slices, and a thin path pushed to the true fingers; every path
is checked densely on the exact polygon (`escape.confirm_path`)."""

from __future__ import annotations

import bisect
from collections import deque

import numpy as np
import shapely

from cagepipe.caging.certify.answers import MARGINAL_FACTOR
from cagepipe.caging.certify.slab_sets import Slabs, edges
from cagepipe.caging.escape import EscapePath, confirm_path, exact_chain

_PUSH_MM = 0.3  # how far a thin path's points may move for the true fingers' exact escape


def route(polygon, a: np.ndarray, b: np.ndarray) -> list:
    """Points from a to b inside `polygon` (both in it): through the midpoints of the shared
    edges of its constrained Delaunay triangles, each leg inside one triangle."""
    triangles = list(shapely.get_parts(shapely.constrained_delaunay_triangles(polygon)))
    tree = shapely.STRtree(triangles)
    edge_of: dict = {}
    for n, tri in enumerate(triangles):
        ring = np.asarray(tri.exterior.coords)[:3]
        for u in range(3):
            edge = tuple(sorted((tuple(ring[u]), tuple(ring[(u + 1) % 3]))))
            edge_of.setdefault(edge, []).append(n)
    neighbours: dict = {n: [] for n in range(len(triangles))}
    for edge, owners in edge_of.items():
        if len(owners) == 2:
            m = 0.5 * (np.array(edge[0]) + np.array(edge[1]))
            neighbours[owners[0]].append((owners[1], m))
            neighbours[owners[1]].append((owners[0], m))
    starts = set(tree.query(shapely.Point(a), predicate="intersects").tolist())
    goals = set(tree.query(shapely.Point(b), predicate="intersects").tolist())
    parent = {n: None for n in starts}
    queue = deque(starts)
    while queue:
        n = queue.popleft()
        if n in goals:
            points = [b]
            while parent[n] is not None:
                n, m = parent[n]
                points.append(m)
            return [a, *points[::-1]]
        for other, m in neighbours[n]:
            if other not in parent:
                parent[other] = (n, m)
                queue.append(other)
    return [a, b]  # not found: confirm_path rejects the path if it is not free


def chain_path(slabs: Slabs, q: np.ndarray, path: list, kind: str) -> EscapePath | None:
    """The exact path of a U chain (T: of fingers thinner by c·δ), checked densely; None
    when the check fails. Its gaps are the true fingers'."""
    configs = [q.copy()]
    here = q[:2].copy()
    for n, (leaf, comp) in enumerate(path):
        th = slabs.middle(leaf)
        parts, _ = slabs.parts(kind, leaf)
        configs.append(np.array([here[0], here[1], th]))  # turn in place into the slab
        if n + 1 < len(path):
            nxt, other = path[n + 1]
            meet = parts[comp].intersection(slabs.parts(kind, nxt)[0][other])
            goal = np.array(meet.representative_point().coords[0])
        else:
            goal = np.array(slabs.probe.coords[0])
        for p in route(parts[comp], here, goal)[1:]:
            configs.append(np.array([p[0], p[1], th]))
        here = goal
    thinner = MARGINAL_FACTOR * slabs.delta if kind == "T" else 0.0
    path = confirm_path(slabs.segments, slabs.offsets, slabs.r_f - thinner, slabs.reach,
                        np.array(configs))  # fmt: skip
    if path is None or not thinner:
        return path
    return EscapePath(path.configurations, path.narrowest_gap_mm - thinner, path.narrowest_at)


def slice_search(slabs: Slabs, q: np.ndarray) -> list | None:
    """Breadth-first search over the exact slices at the slabs' middles (S components, free
    for the true fingers at that θ): within one, a path moves at fixed θ; it turns into the
    next slab's slice at a point where two U components (free over their whole slabs)
    overlap. Returns the steps [(leaf, S component, (U component, next leaf, its U
    component) or None)] from q's slice to the outer S component, or None."""
    owners: dict = {}

    def owner(leaf) -> list[int]:  # the S component holding each U component
        if leaf not in owners:
            parts = slabs.parts("S", leaf)[0]
            owners[leaf] = [
                next(n for n, p in enumerate(parts) if p.contains(u.representative_point()))
                for u in slabs.parts("U", leaf)[0]
            ]
        return owners[leaf]

    leaf = slabs.leaves[slabs.start]
    point = shapely.Point(q[:2])
    start = next((n for n, u in enumerate(slabs.parts("U", leaf)[0]) if u.contains(point)), None)
    if start is None:
        return None
    node = (leaf, owner(leaf)[start])
    parent = {node: None}
    queue = deque([node])
    while queue:
        node = queue.popleft()
        leaf, comp = node
        if comp == slabs.parts("S", leaf)[1]:
            steps, turn = [], None
            while node is not None:
                steps.append((*node, turn))
                node, turn = parent[node] or (None, None)
            return steps[::-1]
        here = bisect.bisect_left(slabs.leaves, leaf)
        for step in (-1, 1):
            other = slabs.leaves[(here + step) % len(slabs.leaves)]
            links = edges(slabs, "U", leaf, other)
            for u, own in enumerate(owner(leaf)):
                if own != comp:
                    continue
                for v in links[u]:
                    nxt = (other, owner(other)[v])
                    if nxt not in parent:
                        parent[nxt] = (node, (u, other, v))
                        queue.append(nxt)
    return None


def slice_path(slabs: Slabs, q: np.ndarray, steps: list) -> EscapePath | None:
    """The exact path of a slice chain (`_slice_search`), checked densely; None when the
    check fails."""
    configs = [q.copy()]
    here = q[:2].copy()
    for leaf, comp, turn in steps:
        th = slabs.middle(leaf)
        configs.append(np.array([here[0], here[1], th]))  # turn in place into the slice
        if turn is None:
            goal = np.array(slabs.probe.coords[0])
        else:
            u, other, v = turn
            meet = slabs.parts("U", leaf)[0][u].intersection(slabs.parts("U", other)[0][v])
            goal = np.array(meet.representative_point().coords[0])
        for p in route(slabs.parts("S", leaf)[0][comp], here, goal)[1:]:
            configs.append(np.array([p[0], p[1], th]))
        here = goal
    return confirm_path(slabs.segments, slabs.offsets, slabs.r_f, slabs.reach,
                        np.array(configs))  # fmt: skip


def pushed(slabs: Slabs, thin: EscapePath) -> EscapePath | None:
    """The thin path pushed to positive clearance for the true fingers (`escape.
    exact_chain`: each point moved within _PUSH_MM, θ within _PUSH_MM/reach, to the largest
    clearance found, the joins checked densely), or None."""
    points = thin.configurations
    room = np.array([_PUSH_MM, _PUSH_MM, _PUSH_MM / max(slabs.reach, 1e-9)])
    free = np.zeros(len(points), dtype=bool)
    owner = np.arange(len(points), dtype=np.int64)
    true, _ = exact_chain(slabs.segments, slabs.offsets, slabs.r_f, slabs.reach,
                          points, points - room, points + room, free, owner,
                          every_box=False)  # fmt: skip
    return true
