"""Developer tools, outside the runtime package: generators of committed files."""
