"""The generated result pages of ``docs/``: one module per page, one Markdown template each.

Every page is made in two steps: ``collect(work) -> dict`` runs (or loads
from the run cache) what the page reports and returns plain JSON data,
which :mod:`skfem_crbf.studies.docs_pages` writes to ``<work>/<page>.json``;
``render(results) -> str`` fills ``templates/<page>.md`` from that file
alone.  Every number in a page, parameters included, comes from the
results or from the code's own defaults recorded in them.
"""
