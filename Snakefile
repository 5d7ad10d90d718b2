# The study workflow: rules live in workflow/rules/*.smk (see README.md).
from pathlib import Path

for rules in sorted(Path(workflow.basedir, "workflow", "rules").glob("*.smk")):
    include: str(rules)
