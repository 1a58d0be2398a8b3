"""Variants: every variant of every variant set that holds photometric lights is processed.

A downstream switch of a variant must bring that variant's results with it, so a light under a
prim whose variant set touches photometric lights is read in each variant (nested variant sets
and several sets on one prim included: their combinations), and its results are authored
inside the same variants of the override layer (``/Set{look=warm}Lamp``), never directly on
the light, where they would beat every variant's.

Which variant sets matter is decided from the prim's specs (Sdf), without switching: a set
matters when one of its variants holds a spec with PhotometricLightAPI or a ``photometric:``
attribute, or any reference or payload (which may bring lights in). Only those sets are
switched, on the stage's session layer, which recomposes the prim's subtree (not the whole
stage); the selections are restored after.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

from .schema import API_NAME

__all__ = ["Selection", "light_variant_sets", "variant_path", "walk_variants"]


def _photometric(spec: Any) -> bool:
    """A prim spec that holds or may change a photometric light: PhotometricLightAPI, a
    ``photometric:`` attribute, or a reference or payload (which may bring lights in)."""
    api = spec.GetInfo("apiSchemas") if spec.HasInfo("apiSchemas") else None
    if api is not None and API_NAME in list(api.GetAddedOrExplicitItems()):
        return True
    if any(name.startswith("photometric:") for name in spec.attributes.keys()):  # noqa: SIM118
        return True
    return bool(spec.hasReferences or spec.hasPayloads)


def _spec_has_lights(spec: Any, matters: Callable[[Any], bool] = _photometric) -> bool:
    """A prim spec (of a variant) whose subtree, variants included, holds a spec for which
    `matters` is true (by default: may hold or change a photometric light)."""
    stack = [spec]
    while stack:
        s = stack.pop()
        if matters(s):
            return True
        for vs in s.variantSets.values():
            stack.extend(v.primSpec for v in vs.variants.values())
        stack.extend(s.nameChildren.values())
    return False


def light_variant_sets(prim: Any, matters: Callable[[Any], bool] = _photometric) -> list[str]:
    """The names of `prim`'s variant sets whose variants may hold photometric lights (with
    `matters`, those with a spec in their variants' subtrees for which it is true)."""
    if not prim.HasVariantSets():
        return []
    names = list(prim.GetVariantSets().GetNames())
    out = []
    for name in names:
        found = False
        for spec in prim.GetPrimStack():
            vs = spec.variantSets.get(name)
            if vs is not None and any(_spec_has_lights(v.primSpec, matters)
                                      for v in vs.variants.values()):
                found = True
                break
        if found:
            out.append(name)
    return out


Selection = tuple[str, str, str]
"""(prim path, variant set, variant): one variant selection."""


def variant_path(path: str, selections: tuple[Selection, ...]) -> str:
    """The path at which a prim's opinions go inside the variants `selections` (outermost
    first): ``/World/Set/Lamp`` in ``look=warm`` on ``/World/Set`` is
    ``/World/Set{look=warm}Lamp``; nested sets and several sets on one prim nest in order."""
    from pxr import Sdf

    out = Sdf.Path(path)
    for prim_path, vset, variant in reversed(selections):   # innermost first
        prefix = Sdf.Path(prim_path)
        out = out.ReplacePrefix(prefix, prefix.AppendVariantSelection(vset, variant))
    return str(out)


def walk_variants(stage: Any, root: Any, visit: Callable[[Any, tuple[Selection, ...]], None],
                  sets: Callable[[Any], list[str]] = light_variant_sets) -> int:
    """Call ``visit(prim, selections)`` for `root`'s subtree in every combination of the
    variants of the light variant sets in it (nested ones revealed by a selection included);
    `visit` sees each subtree prim under the selections in force. Returns the number of
    variant switches made (each recomposes only the switched prim's subtree). `sets` names
    a prim's variant sets to walk (by default :func:`light_variant_sets`)."""
    from pxr import Usd

    switches = 0
    session = stage.GetSessionLayer()

    def pending_sets(top: Any, done: set[tuple[str, str]]) -> Iterator[tuple[Any, str]]:
        for p in Usd.PrimRange(top, Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)):
            if p.IsInstance() or p.IsInstanceProxy():   # nothing in an instance can change
                continue
            for name in sets(p):
                if (str(p.GetPath()), name) not in done:
                    yield p, name
                    return

    def recurse(top_path: str, selections: tuple[Selection, ...],
                done: set[tuple[str, str]]) -> None:
        nonlocal switches
        top = stage.GetPrimAtPath(top_path)
        nxt = next(pending_sets(top, done), None)
        if nxt is None:
            for p in Usd.PrimRange(top, Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)):
                visit(p, selections)
            return
        prim, vset = nxt
        path = str(prim.GetPath())
        vs = prim.GetVariantSets().GetVariantSet(vset)
        before = vs.GetVariantSelection()
        for variant in vs.GetVariantNames():
            with Usd.EditContext(stage, session):
                stage.GetPrimAtPath(path).GetVariantSets().GetVariantSet(vset) \
                    .SetVariantSelection(variant)
            switches += 1
            recurse(top_path, (*selections, (path, vset, variant)), done | {(path, vset)})
        with Usd.EditContext(stage, session):
            spec = session.GetPrimAtPath(path)
            if spec is not None and vset in spec.variantSelections:
                del spec.variantSelections[vset]
            else:
                stage.GetPrimAtPath(path).GetVariantSets().GetVariantSet(vset) \
                    .SetVariantSelection(before)

    recurse(str(root.GetPath()), (), set())
    return switches
