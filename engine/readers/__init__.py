"""Files as rigs and survey contractors export them: surveys and hookload logs (text, Excel, LAS)."""
