"""The browser test of the built book is not part of the default ``pytest`` run.

It needs a built site (``make html``) and Debian's Chromium, so it is collected only
when asked for: ``make test-html`` sets HY51_HTML=1 and runs ``pytest tests/html``.
"""

import os

if os.environ.get("HY51_HTML") != "1":
    collect_ignore_glob = ["test_*.py"]
