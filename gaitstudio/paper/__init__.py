"""The paper's results: runs, tables, claims, and the certify sweep."""
