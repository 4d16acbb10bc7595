"""Lines to stderr at most once per period, each saying how many were left out since the last:
a link's transitions and an endpoint's foreign packets, which can come thousands a second."""

import sys
import time


class RateLimitedLog:
    def __init__(self, every=1.0):
        self.every, self.printed_at, self.left_out = every, -float("inf"), 0

    def line(self, text):
        """Print `text` (stderr: stdout may be a JSON result) unless a line went out less than
        `every` s ago; then only count it."""
        now = time.monotonic()
        if now - self.printed_at < self.every:
            self.left_out += 1
            return
        more = f" ({self.left_out} more since the last line)" if self.left_out else ""
        print(text + more, file=sys.stderr, flush=True)
        self.printed_at, self.left_out = now, 0
