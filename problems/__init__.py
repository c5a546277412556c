"""Design problems shipped with optdesign; each module exposes ``build(**params) -> od.Problem``.

A module registers one problem under its file name with dashes (``crosstube_sea`` ->
``crosstube-sea``), or several through a ``PROBLEMS = {name: builder}`` dict.
"""
