"""Scenes: ready-made problems built from the layers below (the paper's cantilever and
pendulum). Imports: every layer up to output.
"""
