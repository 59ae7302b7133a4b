from rockcd.cli.main import main

main()
