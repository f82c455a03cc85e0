"""The line sim, replay and run print when the anchors file carries a range-bias model."""
from __future__ import annotations

import sys
from typing import Any

from uwbloc.anchors import AnchorSet


def announce(anchors: AnchorSet, path: str | None) -> dict[str, Any] | None:
    """Say on stderr that the pipeline applies the anchors file's range-bias model (never
    silently); returns the metrics' `range_bias` entry (None: no model)."""
    rb = anchors.range_bias
    if rb is None:
        return None
    print(f"range bias: applying the model in {path} ({rb.describe()}): the predicted bias is subtracted "
          "from every reading", file=sys.stderr)
    return {"file": path, "anchors": {str(a): b.to_mapping() for a, b in zip(rb.ids, rb.anchors)}}
