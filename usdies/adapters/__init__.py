"""Adapters: usdies' output brought into other programs' own scenes.

One folder per program. :mod:`usdies.adapters.blender` turns a stage processed for the
``cycles`` target into a ``.blend`` through Blender's own USD importer. usdies' own preview
renderer is :mod:`usdies.render`, not an adapter.
"""
