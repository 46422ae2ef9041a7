from jumpnav.cli.main import main

raise SystemExit(main())
