from slides.cli import main

main()
