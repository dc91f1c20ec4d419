from clunk_study.cli import main

raise SystemExit(main())
