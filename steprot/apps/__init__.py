"""The command-line jobs: ``steprot walk``, ``bench`` and ``executability``.

Each module exposes ``add_arguments(parser)`` and ``run(args) -> int`` (see
:mod:`steprot.cli`); ``steprot experiment`` and ``steprot view`` live with their layers
(:mod:`steprot.campaign.cli`, :mod:`steprot.viewer.cli`).
"""
