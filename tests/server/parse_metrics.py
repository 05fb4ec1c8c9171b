#!/usr/bin/env python3
"""Parses a Prometheus text exposition (stdin) with Prometheus' own Python client parser
(prometheus_client.parser, Debian's python3-prometheus-client) and prints its samples as JSON:
{"<family>": {"type": "<type>", "samples": [{"name", "labels", "value"}, ...]}, ...}.
Exits 1 with the parser's message if the exposition does not parse, or if a family is listed
twice (the text format allows each metric name once). Used by server_metrics_test.cc."""
import json
import sys

from prometheus_client.parser import text_string_to_metric_families


def main() -> int:
    text = sys.stdin.read()
    families = {}
    try:
        for family in text_string_to_metric_families(text):
            if family.name in families:
                print(f"parse_metrics: family {family.name} appears twice", file=sys.stderr)
                return 1
            families[family.name] = {
                "type": family.type,
                "samples": [{"name": s.name, "labels": s.labels, "value": s.value}
                            for s in family.samples],
            }
    except Exception as e:  # the parser raises ValueError, and others on broken lines
        print(f"parse_metrics: the exposition does not parse: {e!r}", file=sys.stderr)
        return 1
    json.dump(families, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
