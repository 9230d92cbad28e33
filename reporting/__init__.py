"""The HTML pages: a study's report (:mod:`.study`) and an estimate's page (:mod:`.estimate_page`).

Both are self-contained (figures embedded as data URIs), rendered from Jinja2
templates in ``templates/``; this layer reads results (a study's store, an
estimate's arrays) and never computes scores of its own.
"""
