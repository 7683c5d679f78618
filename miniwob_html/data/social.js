// Shared vocabulary for the social-media tasks: first names, handle suffixes,
// last names (display names) and post words. Sets window.QWEB_SOCIAL.
(function () {
  const split = function (s) { return s.trim().split(/\s+/); };
  window.QWEB_SOCIAL = {
    first: split(`
      aaron abby adam aiden alex alice amara amber amir andrea andre anita anna arlo
      ava beatrix ben bianca blake bruno caleb camila carla carter celia chloe clara
      colin cora dalia dante daria david deja diego dina dmitri eden elena eli elisa
      emil emma enzo erin ethan eva felix fiona flora gabe gemma george gia gideon
      grace hana harper hugo ian ida ines iris isaac ivan jade jasper jonah joy
      juan julia june kai kara kendra kiara kofi lana lars leah leo lila liam lucas
      luna mae malik maria marco maya mila milo mira nadia nate nia nico nina noah
      nora olga omar oscar owen paige paolo petra quinn rafa rhea rosa ruby ryan
      sade sami sara sean selma silas sofia tara theo tomas uma vera victor wade
      wren xavi yara yusuf zane zara zoe`),
    // Letter suffixes are glued on ("annablog", one word token each); numbers are
    // split off by the tokeniser ("anna12" -> "anna", "12").
    suffix: split(`
      1 2 3 7 9 11 12 21 22 42 77 88 99 101 2000 2020
      xo xx lol hq tv fm art dev blog news zone world life live music photo travel
      games food cooks runs sings plays reads writes codes official real tweets daily
      pro fan now here jr ok bot lab cat dog fox bee sun star moon sky sea rock jazz
      pop film cafe books design studio shop club`),
    last: split(`
      adams baker brooks chen clark cruz diaz evans fischer garcia gray hall hayes
      ito jensen kim lopez mason meyer moreno nakamura nguyen olsen park patel perez
      quinn reed rossi santos silva stone tanaka torres vance wagner ward young`),
    words: split(`
      about after again air all almost also always amazing another answer anyone
      april art autumn away baby back bad beach beautiful bed best better big bike
      bird birthday black blue book bored bread break breakfast bright brother
      build bus busy cake call calm can car care cat chance change cheap city class
      clean coffee cold come cook cool could count crazy cream cup dark day dear
      dinner dog done door dream drink drive early easy eat empty end enjoy enough
      evening ever every exam face fair fall family fast feel few film final find
      fine fire first fish fix flight food forget free fresh friday friend fun
      funny game garden gift give glad goal gold good great green grow guess hair
      half happy hard hate head hear heart heavy hello help here high hike hill
      holiday home hope hot hour house huge idea joke journey juice jump just keep
      key kind kitchen know lake land last late laugh lazy learn leave less letter
      life light like little live long look lost love lucky lunch make many market
      maybe meet milk mind minute miss moment monday money month moon morning move
      movie music near need never new news next nice night noise noon nothing now
      ocean office often old open orange order outside paint paper park party pass
      past peace people perfect phone photo piano pick picnic pizza place plan plant
      play please poem power pretty problem proud quick quiet rain read ready real
      really red rest ride right river road rock room run sad safe salt same save
      say school sea season second see send shop short show sing sister sleep slow
      small smile snow soft song soon sorry soup spring start stay still story
      strange street strong study summer sun sunday sure sweet swim table talk tea
      team tell test thank thing think ticket time tired today together tomorrow
      tonight town train travel tree trip true try tuesday turn under until vacation
      view visit voice wait walk want warm watch water wave weather week weekend
      welcome well wild win wind window winter wish wonder word work world worry
      write wrong year yellow yes yesterday young zoo`),
  };
})();
