"""Views of a walk: Meshcat live viewer and offline HTML recordings (``meshcat_view``), the thesis' figures
(``plots``)."""
